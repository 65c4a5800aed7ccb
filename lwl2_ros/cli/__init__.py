"""The `lwl2` command line. Subcommands import their modules lazily so `lwl2 --help` is fast."""
