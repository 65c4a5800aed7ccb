"""Helpers shared by the `lwl2` commands."""

from __future__ import annotations

import argparse


def add_robot_argument(parser: argparse.ArgumentParser, default: str = "theo") -> None:
    parser.add_argument("--robot", default=default,
                        help=f"robot name (a folder in models/) or path to a robot folder (default {default})")


def add_lookup_arguments(parser: argparse.ArgumentParser) -> None:
    """`--k-max` and `--knn-eps` of the LWL² look-up (the retargeter node's `k_max` and `knn_eps`)."""
    from lwl2_ros.core.lwl2_lookup import DEFAULT_K_MAX, DEFAULT_KNN_EPS

    parser.add_argument("--k-max", type=int, default=DEFAULT_K_MAX,
                        help=f"K: largest number of blended neighbours tried (default {DEFAULT_K_MAX})")
    parser.add_argument("--knn-eps", type=float, default=DEFAULT_KNN_EPS,
                        help="approximate k-NN: neighbours at most (1 + eps) times farther than the exact ones "
                             f"(default {DEFAULT_KNN_EPS:g}; 0 = exact)")


def console():
    """A rich console on stdout for tables; 120 columns wide when not on a terminal."""
    import sys

    from rich.console import Console

    return Console(highlight=False, width=None if sys.stdout.isatty() else 120)
