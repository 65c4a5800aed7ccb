"""Train on a dataset store, measure the held-out errors and export the model folder: what `lwl2 train` runs."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.io.dataset_store import DatasetError, DatasetStore

from .checkpoint import save_checkpoint
from .config import TrainConfig, WaeConfig
from .data import TrainData
from .export import export_model_folder
from .trainer import StepCallback, Trainer, TrainResult

CHECKPOINT_NAME = "checkpoint.pt"


@dataclass
class TrainRun:
    result: TrainResult
    metrics: dict  # Evaluator.full on the best weights + training summary
    manifest: dict  # the exported model folder's manifest
    out_dir: Path


def train_and_export(store: DatasetStore, model_config: WaeConfig, train_config: TrainConfig, out_dir: Path,
                     show_progress: bool = False, console=None, callback: StepCallback | None = None) -> TrainRun:
    """Train (checkpoints to `<out_dir>/checkpoint.pt`), evaluate, export; DatasetError for a missing store."""
    data = TrainData.from_store(store)
    kin = RobotKinematics(store.robot)
    if tuple(kin.joint_names) != tuple(data.joint_names):
        raise DatasetError(f"dataset {store.folder} has joints {list(data.joint_names)} but robot {store.robot!r} "
                           f"has {list(kin.joint_names)}; rebuild with `lwl2 dataset build --robot {store.robot} "
                           "--force`")
    out_dir = Path(out_dir)
    trainer = Trainer(data, model_config, train_config, checkpoint_path=out_dir / CHECKPOINT_NAME,
                      show_progress=show_progress, console=console)
    result = trainer.fit(callback)
    metrics = trainer.evaluator.full(result.model, kin) | {
        "steps": result.steps, "best_step": result.best_step, "stopped_by": result.stopped_by,
        "train_seconds": result.seconds, "ladpp": train_config.ladpp}
    result.checkpoint.metrics.update(metrics)
    save_checkpoint(result.checkpoint, out_dir / CHECKPOINT_NAME)
    from lwl2_ros.core.safety.feasibility import FeasibilityChecker

    manifest = export_model_folder(result.model, result.checkpoint, data, out_dir, metrics,
                                   checker=FeasibilityChecker(kin))
    return TrainRun(result, metrics, manifest, out_dir)
