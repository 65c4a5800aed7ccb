"""`lwl2 experiment latent-map --robot R`: Fig. 5, a 2-D latent space of a robot, with and without LA-DPP.

Trains two LWL² shared latent models with `latent_dim = 2` on the robot's dataset store (same data, seed and
budget; one with LA-DPP domain mini-batches, one with uniform ones), encodes a random sample of the robot domain
poses with each robot encoder and plots the codes side by side, coloured by hand height: both hands below their
shoulders, one hand above its shoulder, both above (FK hand z against shoulder z).

Statistics of each map (on the same poses): `coverage`, the fraction of the cells of a 40 × 40 grid over the
prior's central square [-2, 2]² that hold at least one code; the share of codes inside that square; the
per-axis spread of the codes; `category_area`, the share of those occupied cells where each hand-height category
holds the most codes (set against its share of the poses, it tells how much room the map gives rare poses);
`category_knn_accuracy`, how often the majority category of a code's 15 nearest codes is its own (how well the
map sorts poses by hand height); and the held-out mocap → robot error of the model.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from .common import add_robot_argument, console

DEFAULT_OUT = Path("lwl2_out") / "experiments" / "latent_map"
GRID_HALF, GRID_CELLS, KNN = 2.0, 40, 15
CATEGORIES = ("both hands low", "one hand up", "both hands up")
COLOURS = ("tab:blue", "tab:orange", "tab:red")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--store", type=Path, default=None, help="dataset store (default $LWL2_DATA or ./lwl2_data)")
    parser.add_argument("--steps", type=int, default=1500, help="training steps of each of the two models "
                                                                "(default 1500)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"folder for the PNG (default {DEFAULT_OUT})")
    parser.add_argument("--points", type=int, default=20000,
                        help="robot domain poses encoded and plotted (default 20000, capped at the set's size)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1,
                        help="torch threads per model (default 1: faster than 2 for these small nets)")
    parser.add_argument("--jobs", type=int, default=None,
                        help="models trained at once in worker processes (default: 2, or 1 on a 1-core machine)")


def hand_height_category(kin, q: np.ndarray) -> np.ndarray:
    """(n, n_joints) poses → (n,) int: number of hands whose FK z is above that of their shoulder (0, 1, 2)."""
    joi = kin.joi_positions_many(q)  # (n, 6, 3): r_shoulder, r_elbow, r_hand, l_shoulder, l_elbow, l_hand
    return (joi[:, 2, 2] > joi[:, 0, 2]).astype(int) + (joi[:, 5, 2] > joi[:, 3, 2]).astype(int)


def map_statistics(codes: np.ndarray, category: np.ndarray) -> dict:
    """Spread and organisation of (n, 2) codes with (n,) hand-height categories (module docstring)."""
    from scipy.spatial import cKDTree

    inside = np.all(np.abs(codes) < GRID_HALF, axis=1)  # (n,)
    cells = np.floor((codes[inside] + GRID_HALF) / (2 * GRID_HALF) * GRID_CELLS).astype(int)  # (n_in, 2)
    cell_ids, cell_of = np.unique(cells[:, 0] * GRID_CELLS + cells[:, 1], return_inverse=True)
    occupied = len(cell_ids)
    counts = np.zeros((occupied, 3), dtype=int)  # (cells, categories) codes per occupied cell
    np.add.at(counts, (cell_of.ravel(), category[inside]), 1)
    majority = np.argmax(counts, axis=1)  # (cells,)
    area = {CATEGORIES[c]: float(np.mean(majority == c)) if occupied else 0.0 for c in range(3)}
    k = min(KNN, len(codes) - 1)
    if k >= 1:
        _, nn = cKDTree(codes).query(codes, k=k + 1)  # (n, k + 1), the first is the point itself
        votes = np.stack([np.count_nonzero(category[nn[:, 1:]] == c, axis=1) for c in range(3)], axis=1)  # (n, 3)
        accuracy = float(np.mean(np.argmax(votes, axis=1) == category))
    else:
        accuracy = float("nan")
    return {"coverage": occupied / GRID_CELLS**2, "inside_square": float(inside.mean()),
            "code_std": [float(s) for s in codes.std(axis=0)], "category_knn_accuracy": accuracy,
            "category_area": area}


def train_map(task: tuple, report) -> dict:
    """One 2-D model (a worker task): (store root, robot, rows, steps, seed, threads, ladpp) → its codes of the
    robot domain rows (P, 2) and training facts; report("with_ladpp" | "without_ladpp", steps done) on the way."""
    from lwl2_ros.io.dataset_store import DatasetStore
    from lwl2_ros.learning.config import TrainConfig, WaeConfig
    from lwl2_ros.learning.data import TrainData
    from lwl2_ros.learning.evaluate import encode
    from lwl2_ros.learning.trainer import Trainer

    root, robot, rows, steps, seed, threads, ladpp = task
    key = "with_ladpp" if ladpp else "without_ladpp"
    data = TrainData.from_store(DatasetStore(root, robot))
    cfg = TrainConfig(steps=steps, ladpp=ladpp, seed=seed, threads=threads, patience=0,
                      eval_every=max(1, min(250, steps // 4)))
    done = [0]

    def step(trainer, n: int, logs: dict) -> None:
        if n % 25 == 0 or n == steps:
            report(key, n - done[0])
            done[0] = n

    result = Trainer(data, WaeConfig(latent_dim=2), cfg).fit(step)
    codes = encode(result.model, "robot", data.z_robot(data.robot_q[rows])).astype(float)  # (P, 2)
    best = min(result.history, key=lambda h: h["cross_rad"])
    return {"codes": codes, "val_cross_rad": float(best["cross_rad"]), "train_seconds": result.seconds,
            "steps": result.steps}


def run(args: argparse.Namespace) -> int:
    import os

    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.io.dataset_store import DatasetError, DatasetStore, default_store
    from lwl2_ros.learning.data import TrainData
    from lwl2_ros.learning.workers import run_tasks

    from .main import print_json

    if args.steps < 1:
        raise ConfigError(f"--steps must be an integer >= 1, got {args.steps}")
    if args.points < 2:
        raise ConfigError(f"--points must be an integer >= 2, got {args.points}")
    if not 1 <= args.threads <= 256:
        raise ConfigError(f"--threads must be an integer in [1, 256], got {args.threads}")
    if args.jobs is not None and not 1 <= args.jobs <= 64:
        raise ConfigError(f"--jobs must be an integer in [1, 64], got {args.jobs}")
    jobs = args.jobs or min(2, os.cpu_count() or 1)
    out = console()
    started = time.perf_counter()
    kin = RobotKinematics(args.robot)
    store = DatasetStore(args.store or default_store(), kin.spec.name)
    data = TrainData.from_store(store)
    if tuple(kin.joint_names) != tuple(data.joint_names):
        raise DatasetError(f"dataset {store.folder} has joints {list(data.joint_names)} but robot {kin.spec.name!r} "
                           f"has {list(kin.joint_names)}; rebuild with `lwl2 dataset build --robot {kin.spec.name} "
                           "--force`")
    rng = np.random.default_rng([args.seed, 5])
    rows = np.sort(rng.choice(len(data.robot_q), min(args.points, len(data.robot_q)), replace=False))
    q = data.robot_q[rows]  # (P, n)
    category = hand_height_category(kin, q)  # (P,)
    out.print(f"latent map of {kin.spec.name} from {store.folder}: two 2-D models, {args.steps} steps each, "
              f"seed {args.seed}; {len(q)} robot domain poses plotted ("
              + ", ".join(f"{np.mean(category == c):.0%} {name}" for c, name in enumerate(CATEGORIES))
              + f"); {jobs} worker(s)")
    progress = Progress(TextColumn("{task.description:<16}"), BarColumn(bar_width=30), MofNCompleteColumn(),
                        TimeElapsedColumn(), console=out)
    bars = {key: progress.add_task(key.replace("_", " ").replace("ladpp", "LA-DPP"), total=args.steps)
            for key in ("without_ladpp", "with_ladpp")}
    tasks = [(store.root, kin.spec.name, rows, args.steps, args.seed, args.threads, ladpp) for ladpp in (False, True)]
    with progress:
        trained = run_tasks(train_map, tasks, jobs, lambda key, n: progress.update(bars[key], advance=n))
    maps: dict[str, dict] = {}
    for ladpp, t in zip((False, True), trained):
        maps["with_ladpp" if ladpp else "without_ladpp"] = {
            "codes": t["codes"], "stats": map_statistics(t["codes"], category) | {
                k: t[k] for k in ("val_cross_rad", "train_seconds", "steps")}}
    args.out.mkdir(parents=True, exist_ok=True)
    figure = args.out / f"fig5_latent_map_{kin.spec.name}.png"
    plot_maps(maps, category, kin.spec.name, args.steps, figure)
    seconds = time.perf_counter() - started
    for key, m in maps.items():
        s = m["stats"]
        out.print(f"{key.replace('_', ' ')}: coverage {s['coverage']:.1%} of the [-2, 2]² grid, "
                  f"{s['inside_square']:.1%} of codes inside it, std {s['code_std'][0]:.2f}/{s['code_std'][1]:.2f}, "
                  f"hand-height k-NN accuracy {s['category_knn_accuracy']:.1%}, held-out mocap → robot "
                  f"{s['val_cross_rad']:.3f} rad; cells won by "
                  + ", ".join(f"{name} {share:.0%}" for name, share in s["category_area"].items()))
    out.print(f"figure {figure}; {seconds:.0f} s")
    if args.json:
        print_json({"figure": str(figure), "with_ladpp": maps["with_ladpp"]["stats"]["coverage"],
                    "without_ladpp": maps["without_ladpp"]["stats"]["coverage"], "seconds": seconds,
                    "robot": kin.spec.name, "steps": args.steps, "seed": args.seed, "points": int(len(q)), "jobs": jobs,
                    "categories": {name: int(np.count_nonzero(category == c)) for c, name in enumerate(CATEGORIES)},
                    "statistics": {k: m["stats"] for k, m in maps.items()}})
    return 0


def plot_maps(maps: dict[str, dict], category: np.ndarray, robot: str, steps: int, path: Path) -> None:
    """The two latent maps side by side, codes coloured by hand-height category (rare categories drawn last)."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    fig = Figure(figsize=(13, 6.4), dpi=110, layout="constrained")
    axes = fig.subplots(1, 2)
    lim = max(3.0, max(float(np.percentile(np.abs(m["codes"]), 99.5)) for m in maps.values()) * 1.1)
    for ax, key in zip(axes, ("without_ladpp", "with_ladpp")):
        codes, s = maps[key]["codes"], maps[key]["stats"]
        for c in range(3):
            pick = category == c
            ax.scatter(codes[pick, 0], codes[pick, 1], s=2 if c == 0 else 3, c=COLOURS[c], linewidths=0,
                       alpha=0.6 if c == 0 else 0.85, label=f"{CATEGORIES[c]} ({np.count_nonzero(pick)})")
        ax.add_patch(Rectangle((-GRID_HALF, -GRID_HALF), 2 * GRID_HALF, 2 * GRID_HALF, fill=False, edgecolor="grey",
                               linestyle="--"))
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("z1")
        ax.set_ylabel("z2")
        ax.set_title(f"{'with' if key == 'with_ladpp' else 'without'} LA-DPP mini-batches\ncoverage "
                     f"{s['coverage']:.0%} of the dashed square's cells, hand-height 15-NN accuracy "
                     f"{s['category_knn_accuracy']:.0%}", fontsize=10)
        ax.legend(loc="upper right", fontsize=8, markerscale=4)
    fig.suptitle(f"Fig. 5 — 2-D latent space of {robot}'s robot domain poses ({steps} training steps each)")
    fig.savefig(path)
