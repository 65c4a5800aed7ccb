"""`lwl2 train --robot R`: train the LWL² shared latent space (WAE) or the ALE baseline on the dataset store,
print the held-out errors and export the run-time model folder (ONNX encoders/decoder, pose bank, manifest)."""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import add_robot_argument, console

DEFAULT_MINUTES_CAP = 18.0  # wall-time cap of a default run (training only; loading and export add ~1 min)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--store", type=Path, default=None, help="dataset store (default $LWL2_DATA or ./lwl2_data)")
    parser.add_argument("--out", type=Path, default=None,
                        help="model folder to write (default lwl2_out/models/<robot>/<method>)")
    parser.add_argument("--method", choices=("lwl2", "ale"), default="lwl2",
                        help="lwl2: per-domain WAEs (default); ale: the ALE baseline (two associated VAEs)")
    parser.add_argument("--latent-dim", type=int, default=None, help="latent dimension (default 8)")
    budget = parser.add_mutually_exclusive_group()
    budget.add_argument("--steps", type=int, default=None,
                        help=f"training steps (default 12000, capped at {DEFAULT_MINUTES_CAP:g} minutes)")
    budget.add_argument("--minutes", type=float, default=None, help="wall-time budget instead of a step count")
    parser.add_argument("--no-ladpp", action="store_true", help="uniform domain mini-batches instead of LA-DPP")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=None, help="torch threads (default 2)")


def run(args: argparse.Namespace) -> int:
    import time

    from rich.table import Table

    from lwl2_ros.io.dataset_store import DatasetStore, default_store
    from lwl2_ros.learning.config import TrainConfig, model_config_for
    from lwl2_ros.learning.pipeline import train_and_export

    from .main import print_json

    out = console()
    root = args.store or default_store()
    store = DatasetStore(root, args.robot)
    model_overrides = {} if args.latent_dim is None else {"latent_dim": args.latent_dim}
    model_cfg = model_config_for(args.method, **model_overrides)
    train_overrides: dict = {"seed": args.seed, "ladpp": not args.no_ladpp}
    if args.steps is not None:
        train_overrides["steps"] = args.steps
    if args.minutes is not None:
        train_overrides |= {"minutes": args.minutes, "steps": 100_000_000}
    if args.steps is None and args.minutes is None:
        # the default: the step budget, capped in wall time so a default run ends within 20 minutes even on
        # a busy 2-core machine (pass --steps for a run that is reproducible step for step)
        train_overrides["minutes"] = DEFAULT_MINUTES_CAP
    if args.threads is not None:
        train_overrides["threads"] = args.threads
    train_cfg = TrainConfig(**train_overrides)
    out_dir = args.out or Path("lwl2_out") / "models" / args.robot / args.method
    budget_text = (f"{args.minutes:g} min budget" if args.minutes is not None else f"{train_cfg.steps} steps"
                   + (f" (at most {train_cfg.minutes:g} min)" if train_cfg.minutes is not None else ""))
    out.print(f"train {args.method} on {store.folder}: latent_dim {model_cfg.latent_dim}, " + budget_text
              + f", LA-DPP {'on' if train_cfg.ladpp else 'off'}, seed {train_cfg.seed} → {out_dir}")
    started = time.perf_counter()
    trained = train_and_export(store, model_cfg, train_cfg, out_dir, show_progress=True, console=out)
    seconds = time.perf_counter() - started
    m = trained.metrics

    table = Table(title=f"{args.method} on {args.robot}: held-out errors (best step {m['best_step']} of "
                        f"{m['steps']}, stopped by {m['stopped_by']})")
    table.add_column("what")
    table.add_column("error", justify="right")
    rows = [("robot reconstruction, joints", f"{m['rec_robot_rad']:.3f} rad"),
            ("robot reconstruction, hands (FK)", f"{m['rec_robot_hand_mm']:.1f} mm"),
            ("mocap reconstruction, bone directions", f"{m['rec_human_deg']:.1f}°"),
            ("mocap → robot (decoder), joints", f"{m['cross_rad']:.3f} rad"),
            ("mocap → robot (decoder), hands (FK)", f"{m['cross_hand_mm']:.1f} mm"),
            ("mocap → robot (nearest bank pose), hands", f"{m['knn1_hand_mm']:.1f} mm"),
            ("robot → mocap, bone directions", f"{m['cross_human_deg']:.1f}°"),
            ("latent consensus ‖Q_h − Q_r‖", f"{m['consensus']:.3f}")]
    for row in rows:
        table.add_row(*row)
    out.print(table)
    out.print(f"model folder {out_dir} ({trained.manifest['pose_bank']['poses']} bank poses); "
              f"{seconds:.0f} s in all, {m['train_seconds']:.0f} s training")
    if args.json:
        print_json({"robot": args.robot, "method": args.method, "out": str(out_dir), "seconds": seconds,
                    "latent_dim": model_cfg.latent_dim, "steps": m["steps"], "best_step": m["best_step"],
                    "stopped_by": m["stopped_by"], "ladpp": train_cfg.ladpp, "seed": train_cfg.seed,
                    "metrics": m, "files": {k: v["file"] for k, v in trained.manifest["files"].items()}})
    return 0
