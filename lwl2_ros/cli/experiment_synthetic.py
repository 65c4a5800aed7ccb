"""`lwl2 experiment synthetic`: the paper's synthetic experiments (Fig. 2 and Fig. 3, §V-A).

Fig. 2: a WAE with a uniform prior on [-1, 1]² trained on uniform and on imbalanced 2-D data, with uniform and with
LA-DPP mini-batches (codes and decoded prior grids). Fig. 3: X (2-D) → Y (3-D) transfer through the shared latent
space from 10 glue pairs and unpaired domain sets, against a net trained on the glue pairs only; transfer errors
are mean ‖Y_pred − Y_true‖ on a held-out uniform test set, averaged over seeds. See lwl2_ros/learning/synthetic.py.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import numpy as np

from .common import console

DEFAULT_OUT = Path("lwl2_out") / "experiments" / "synthetic"
FULL_SEEDS, QUICK_SEEDS = 3, 1
LABELS = {"glue_only": "glue pairs only (feed-forward)", "balanced": "shared latent, balanced sets",
          "imbalanced": "shared latent, imbalanced sets", "imbalanced_ladpp": "shared latent, imbalanced + LA-DPP"}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help=f"reduced training budget and {QUICK_SEEDS} seed (tens of seconds instead of minutes)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"folder for the PNGs (default {DEFAULT_OUT})")
    parser.add_argument("--seed", type=int, default=0, help="first seed; seeds are SEED, SEED+1, ... (default 0)")
    parser.add_argument("--seeds", type=int, default=None,
                        help=f"Fig. 3 trials to average (default {FULL_SEEDS}, {QUICK_SEEDS} with --quick)")
    parser.add_argument("--jobs", type=int, default=None,
                        help="models trained at once in worker processes (default: 2, or 1 on a 1-core machine)")
    parser.add_argument("--steps", type=int, default=None,
                        help="training steps of each shared-latent model (default 1500, 350 with --quick)")


def _config(args: argparse.Namespace):
    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.learning.synthetic import SyntheticConfig

    if args.seed < 0:
        raise ConfigError(f"--seed must be an integer >= 0, got {args.seed}")
    if args.seeds is not None and not 1 <= args.seeds <= 100:
        raise ConfigError(f"--seeds must be an integer in [1, 100], got {args.seeds}")
    if args.steps is not None and args.steps < 1:
        raise ConfigError(f"--steps must be an integer >= 1, got {args.steps}")
    if args.jobs is not None and not 1 <= args.jobs <= 64:
        raise ConfigError(f"--jobs must be an integer in [1, 64], got {args.jobs}")
    cfg = SyntheticConfig.quick() if args.quick else SyntheticConfig()
    if args.steps is not None:
        cfg.steps = args.steps
    n_seeds = args.seeds or (QUICK_SEEDS if args.quick else FULL_SEEDS)
    return cfg, list(range(args.seed, args.seed + n_seeds))


def run(args: argparse.Namespace) -> int:
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
    from rich.table import Table

    from lwl2_ros.learning.synthetic import METHODS, run_synthetic, total_steps

    from .main import print_json

    cfg, seeds = _config(args)
    jobs = args.jobs or min(2, os.cpu_count() or 1)
    out = console()
    args.out.mkdir(parents=True, exist_ok=True)
    out.print(f"synthetic experiments{' (quick)' if args.quick else ''}: Fig. 2 on seed {seeds[0]}, Fig. 3 on seeds "
              f"{seeds}; {cfg.steps} steps per shared-latent model, batch {cfg.batch_size}, {cfg.n_domain} rows per "
              f"domain set, {cfg.n_glue} glue pairs, {jobs} worker(s) → {args.out}")
    progress = Progress(TextColumn("{task.description:<40}"), BarColumn(bar_width=24), MofNCompleteColumn(),
                        TimeElapsedColumn(), console=out)
    task = progress.add_task("", total=total_steps(cfg, len(seeds)))
    with progress:
        result = run_synthetic(cfg, seeds, lambda phase, n: progress.update(task, advance=n, description=phase),
                               jobs=jobs)
    errors = result.mean_errors()

    table = Table(title=f"Fig. 3: X → Y transfer error on {cfg.n_test} uniform test points, mean over "
                        f"{len(seeds)} seed(s)")
    table.add_column("method")
    table.add_column("mean ‖Y_pred − Y_true‖", justify="right")
    table.add_column("per seed", justify="right")
    for m in METHODS:
        table.add_row(LABELS[m], f"{errors[m]:.4f}", "  ".join(f"{t.errors[m]:.4f}" for t in result.trials))
    out.print(table)
    fig2 = {r.dataset: {} for r in result.fig2}
    for r in result.fig2:
        fig2[r.dataset]["ladpp" if r.ladpp else "uniform_batches"] = r.summary()
    if result.fig2:
        sq = result.fig2[0].square
        table2 = Table(title=f"Fig. 2: WAE with a uniform prior on [-1, 1]²; the imbalanced set has "
                             f"{100 * cfg.imbalance_fraction:.0f} % of its rows in a square covering "
                             f"{100 * sq.area_fraction:.0f} % of the domain")
        for col in ("data", "batches", "prior cells holding codes", "prior decoding outside the domain",
                    "prior decoding into the square", "rec. error (uniform test)"):
            table2.add_column(col, justify="left" if col in ("data", "batches") else "right")
        for r in result.fig2:
            table2.add_row(r.dataset, "LA-DPP" if r.ladpp else "uniform", f"{100 * r.latent_coverage:.0f} %",
                           f"{100 * r.decoded_outside:.1f} %", f"{100 * r.square_share_latent:.1f} %",
                           f"{r.rec_err:.4f}")
        out.print(table2)

    fig2_path = args.out / "fig2_wae_ladpp.png"
    fig3_path = args.out / "fig3_shared_latent.png"
    plot_fig2(result.fig2, fig2_path)
    plot_fig3(result.trials[0], errors, len(seeds), fig3_path)
    ordering = {"balanced_beats_glue_only": errors["balanced"] < errors["glue_only"],
                "ladpp_beats_imbalanced": errors["imbalanced_ladpp"] < errors["imbalanced"]}
    out.print(f"shared latent (balanced) beats glue only: {ordering['balanced_beats_glue_only']}; LA-DPP beats "
              f"uniform batches on imbalanced sets: {ordering['ladpp_beats_imbalanced']}; "
              f"{result.seconds:.0f} s; figures {fig2_path}, {fig3_path}")
    if args.json:
        print_json({"glue_only_err": errors["glue_only"], "balanced_err": errors["balanced"],
                    "imbalanced_err": errors["imbalanced"], "imbalanced_ladpp_err": errors["imbalanced_ladpp"],
                    "figure": str(fig3_path), "fig2_figure": str(fig2_path), "seconds": result.seconds,
                    "seeds": seeds, "jobs": result.jobs, "quick": bool(args.quick), "ordering": ordering,
                    "per_seed": [{"seed": t.seed, **t.errors} for t in result.trials], "fig2": fig2,
                    "config": cfg.to_dict()})
    return 0


# ---------------------------------------------------------------- figures
def _colours(x: np.ndarray, square) -> np.ndarray:
    """(n, 2) points of [-1, 1]² → (n, 3) RGB by position; points of the dense square in black."""
    rgb = np.column_stack([0.5 + 0.45 * x[:, 0], 0.5 + 0.45 * x[:, 1], 0.75 - 0.25 * x[:, 0]])  # (n, 3)
    rgb[square.contains(x)] = 0.0
    return np.clip(rgb, 0.0, 1.0)


def _square(ax, square, **kw) -> None:
    from matplotlib.patches import Rectangle

    c1, c2 = square.centre
    ax.add_patch(Rectangle((c1 - square.half, c2 - square.half), 2 * square.half, 2 * square.half, fill=False,
                           **({"edgecolor": "red", "linewidth": 1.2} | kw)))


def _frame(ax, title: str) -> None:
    ax.set_xlim(-1.15, 1.15)
    ax.set_ylim(-1.15, 1.15)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.tick_params(labelsize=7)


def plot_fig2(runs: list, path: Path) -> None:
    """Rows: uniform / imbalanced data; columns: data, then codes and decoded prior grid per batch kind."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    datasets = list(dict.fromkeys(r.dataset for r in runs))
    fig = Figure(figsize=(18, 4.0 * len(datasets)), dpi=110)
    axes = fig.subplots(len(datasets), 5, squeeze=False)
    for row, name in enumerate(datasets):
        mine = {r.ladpp: r for r in runs if r.dataset == name}
        data, square = mine[False].data, mine[False].square
        ax = axes[row, 0]
        ax.scatter(data[:, 0], data[:, 1], s=2, c=_colours(data, square), linewidths=0)
        _square(ax, square)
        _frame(ax, f"{name} data set ({100 * square.contains(data).mean():.0f} % in the red square)")
        for k, ladpp in enumerate((False, True)):
            r = mine[ladpp]
            kind = "LA-DPP batches" if ladpp else "uniform batches"
            ax = axes[row, 1 + 2 * k]
            ax.scatter(r.codes[:, 0], r.codes[:, 1], s=2, c=_colours(r.data, square), linewidths=0)
            ax.add_patch(Rectangle((-1, -1), 2, 2, fill=False, edgecolor="grey", linestyle="--"))
            _frame(ax, f"codes Q(x), {kind} (black: the square)\nin {100 * r.latent_coverage:.0f} % of the "
                       "prior's 10 × 10 cells")
            ax = axes[row, 2 + 2 * k]
            ax.scatter(r.decoded_grid[:, 0], r.decoded_grid[:, 1], s=3, c="tab:blue", linewidths=0)
            _square(ax, square)
            ax.add_patch(Rectangle((-1, -1), 2, 2, fill=False, edgecolor="grey", linestyle="--"))
            _frame(ax, f"P(z) of a prior grid, {kind}\n{100 * r.decoded_outside:.0f} % outside the domain, "
                       f"{100 * r.square_share_latent:.0f} % in the square\nreconstruction error {r.rec_err:.4f}")
    fig.suptitle("Fig. 2 — WAE with a uniform prior on [-1, 1]²: uniform vs LA-DPP mini-batches", fontsize=11)
    fig.tight_layout()
    fig.savefig(path)


def plot_fig3(trial, errors: dict[str, float], n_seeds: int, path: Path) -> None:
    """Row 1: the sets; row 2: predicted Y on the test set (3-D); row 3: error maps over X, per method."""
    from matplotlib.figure import Figure

    from lwl2_ros.learning.synthetic import METHODS

    d = trial.data
    fig = Figure(figsize=(18, 13), dpi=100)
    grid = fig.add_gridspec(3, 5, width_ratios=[1, 1, 1, 1, 0.05])

    def glue(ax) -> None:
        ax.scatter(d.glue_x[:, 0], d.glue_x[:, 1], s=40, marker="*", c="red", edgecolors="k", linewidths=0.5,
                   label="glue pairs", zorder=3)

    ax = fig.add_subplot(grid[0, 0])
    ax.scatter(d.x_balanced[:, 0], d.x_balanced[:, 1], s=1.5, c="tab:blue", linewidths=0)
    glue(ax)
    _frame(ax, "X balanced set and the 10 glue points")
    ax = fig.add_subplot(grid[0, 1])
    ax.scatter(d.x_imbalanced[:, 0], d.x_imbalanced[:, 1], s=1.5, c="tab:blue", linewidths=0)
    _square(ax, d.x_square)
    glue(ax)
    _frame(ax, "X imbalanced set (half in the red square)")
    ax = fig.add_subplot(grid[0, 2], projection="3d")
    ax.scatter(d.y_imbalanced[:, 0], d.y_imbalanced[:, 1], d.y_imbalanced[:, 2], s=1, c="tab:green", linewidths=0)
    ax.set_title(f"Y imbalanced set (half over g of the square at {d.y_square.centre})", fontsize=9)
    ax = fig.add_subplot(grid[0, 3], projection="3d")
    ax.scatter(d.test_y[:, 0], d.test_y[:, 1], d.test_y[:, 2], s=1, c=d.test_y[:, 2], cmap="viridis", linewidths=0)
    ax.set_title("ground truth Y = g(X) on the test set\ng(x) = (x1, x2, sin πx1 cos πx2)", fontsize=9)
    vmax = max(float(np.linalg.norm(trial.predictions[m] - d.test_y, axis=1).max()) for m in METHODS)
    vmax = min(vmax, 1.0)
    sc = None
    for col, m in enumerate(METHODS):
        pred = trial.predictions[m]  # (T, 3)
        err = np.linalg.norm(pred - d.test_y, axis=1)  # (T,)
        ax = fig.add_subplot(grid[1, col], projection="3d")
        ax.scatter(pred[:, 0], pred[:, 1], pred[:, 2], s=1, c=d.test_y[:, 2], cmap="viridis", linewidths=0)
        ax.set_xlim(-1.1, 1.1)
        ax.set_ylim(-1.1, 1.1)
        ax.set_zlim(-1.1, 1.1)
        ax.set_title(f"{LABELS[m]}\nY_pred, mean error {errors[m]:.3f} ({n_seeds} seed(s))", fontsize=9)
        ax = fig.add_subplot(grid[2, col])
        sc = ax.scatter(d.test_x[:, 0], d.test_x[:, 1], s=4, c=err, cmap="magma_r", vmin=0.0, vmax=vmax,
                        linewidths=0)
        glue(ax)
        if m.startswith("imbalanced"):
            _square(ax, d.x_square, edgecolor="tab:blue")
            _square(ax, d.y_square, edgecolor="tab:green")
        _frame(ax, f"‖Y_pred − Y_true‖ over X, seed {trial.seed}: {trial.errors[m]:.3f}")
    fig.colorbar(sc, cax=fig.add_subplot(grid[2, 4]), label="‖Y_pred − Y_true‖")
    fig.suptitle("Fig. 3 — X → Y transfer through the shared latent space from 10 glue pairs "
                 "(squares: dense regions of the X set, blue, and of the Y set, green)", fontsize=11)
    fig.savefig(path, bbox_inches="tight")
