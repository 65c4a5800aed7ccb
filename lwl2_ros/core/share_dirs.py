"""Where the package's data folders (`models/`, `config/`, `launch/`) are found, in every way lwl2_ros is installed:
the source tree (a checkout, `pip install -e .`), the install prefix the package itself lies in (a plain `colcon
build` or `pip install`: `<prefix>/share/lwl2_ros/<folder>`), the prefixes of `AMENT_PREFIX_PATH` (a sourced ROS
workspace) and the Python environment's `share/` (pip's data files). No ROS import: the prefix is read off the
package's own location."""

from __future__ import annotations

import os
import sys
from pathlib import Path

PACKAGE = "lwl2_ros"


def install_prefix(package_dir: Path | None = None) -> Path | None:
    """The prefix `<prefix>/lib/pythonX.Y/site-packages/lwl2_ros` of an installed package (None in a checkout)."""
    pkg = (package_dir or Path(__file__).resolve().parents[1]).resolve()
    site, pyver, lib = pkg.parent, pkg.parent.parent, pkg.parent.parent.parent
    if site.name in ("site-packages", "dist-packages") and pyver.name.startswith("python") and lib.name == "lib":
        return lib.parent
    return None


def share_dirs(folder: str, package_dir: Path | None = None) -> list[Path]:
    """Candidate `<...>/<folder>` directories, most specific first (existing or not, without repeats)."""
    pkg = (package_dir or Path(__file__).resolve().parents[1]).resolve()
    dirs = [pkg.parent / folder]  # the source tree
    prefixes = [install_prefix(pkg)]
    prefixes += [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    prefixes.append(Path(sys.prefix))
    dirs += [prefix / "share" / PACKAGE / folder for prefix in prefixes if prefix is not None]
    unique: list[Path] = []
    for d in dirs:
        if d not in unique:
            unique.append(d)
    return unique
