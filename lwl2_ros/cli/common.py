"""Helpers shared by the `lwl2` commands."""

from __future__ import annotations

import argparse


def add_robot_argument(parser: argparse.ArgumentParser, default: str = "theo") -> None:
    parser.add_argument("--robot", default=default,
                        help=f"robot name (a folder in models/) or path to a robot folder (default {default})")


def console():
    """A rich console on stdout for tables; 120 columns wide when not on a terminal."""
    import sys

    from rich.console import Console

    return Console(highlight=False, width=None if sys.stdout.isatty() else 120)
