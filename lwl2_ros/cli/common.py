"""Helpers shared by the `lwl2` commands."""

from __future__ import annotations

import argparse


def add_robot_argument(parser: argparse.ArgumentParser, default: str = "theo") -> None:
    parser.add_argument("--robot", default=default,
                        help=f"robot name (a folder in models/) or path to a robot folder (default {default})")


def add_lookup_arguments(parser: argparse.ArgumentParser) -> None:
    """`--k-max`, `--knn-eps`, `--fit`, `--k-fit` and `--ridge` of the LWL² look-up and `--refine`,
    `--refine-posture`, `--refine-box` of the refinement after it (the retargeter node's parameters of the
    same names, with `refine_` for `refine`)."""
    from lwl2_ros.core.retarget.joi_refine import DEFAULT_REFINE_BOX, DEFAULT_REFINE_ITERATIONS, DEFAULT_REFINE_POSTURE
    from lwl2_ros.core.retarget.lwl2_lookup import (
        DEFAULT_FIT,
        DEFAULT_K_FIT,
        DEFAULT_K_MAX,
        DEFAULT_KNN_EPS,
        DEFAULT_RIDGE,
        FITS,
    )

    parser.add_argument("--k-max", type=int, default=DEFAULT_K_MAX,
                        help=f"K: largest number of blended neighbours tried (default {DEFAULT_K_MAX})")
    parser.add_argument("--knn-eps", type=float, default=DEFAULT_KNN_EPS,
                        help="approximate k-NN: neighbours at most (1 + eps) times farther than the exact ones "
                             f"(default {DEFAULT_KNN_EPS:g}; 0 = exact)")
    parser.add_argument("--fit", choices=FITS, default=DEFAULT_FIT,
                        help="average: the paper's weighted averages, k = K..1; linear: first a locally weighted "
                             f"linear fit over --k-fit neighbours (default {DEFAULT_FIT})")
    parser.add_argument("--k-fit", type=int, default=DEFAULT_K_FIT,
                        help=f"neighbours of the linear fit (default {DEFAULT_K_FIT})")
    parser.add_argument("--ridge", type=float, default=DEFAULT_RIDGE,
                        help=f"slope regularisation of the linear fit (default {DEFAULT_RIDGE:g})")
    parser.add_argument("--refine", type=int, default=DEFAULT_REFINE_ITERATIONS, metavar="N",
                        help="most Gauss-Newton steps of the LWL² pose towards the frame's joint-of-interest targets "
                             "(fewer once a step no longer helps), kept when feasible "
                             f"(default {DEFAULT_REFINE_ITERATIONS}; 0 = the look-up alone)")
    parser.add_argument("--refine-posture", type=float, default=DEFAULT_REFINE_POSTURE, metavar="W",
                        help="weight pulling the refinement back to the LWL² pose "
                             f"(default {DEFAULT_REFINE_POSTURE:g})")
    parser.add_argument("--refine-box", type=float, default=DEFAULT_REFINE_BOX, metavar="F",
                        help="the refined target stays within F x velocity limits x frame interval of the last "
                             f"target (default {DEFAULT_REFINE_BOX:g}; 0 = no bound)")


def lookup_options(args: argparse.Namespace) -> dict:
    """The look-up's and the refinement's keyword arguments (`MethodRunner`) from `add_lookup_arguments`'
    options."""
    return {"k_max": args.k_max, "knn_eps": args.knn_eps, "fit": args.fit, "k_fit": args.k_fit,
            "ridge": args.ridge, "refine_iterations": args.refine, "refine_posture": args.refine_posture,
            "refine_box": args.refine_box}


def console():
    """A rich console on stdout for tables; 120 columns wide when not on a terminal."""
    import sys

    from rich.console import Console

    return Console(highlight=False, width=None if sys.stdout.isatty() else 120)
