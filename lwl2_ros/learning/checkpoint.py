"""Training checkpoints: config, data statistics, joint names, robot, state dicts, step and metrics.

Saved with `torch.save` to a temporary file in the same folder, flushed to disk and renamed over the target,
so an interrupted run always leaves the last complete checkpoint. Loaded with `weights_only=True` (plain
containers and tensors only).
"""

from __future__ import annotations

import os
import pickle
import zipfile
from dataclasses import asdict, dataclass, field
from pathlib import Path

import torch
from torch import nn

from lwl2_ros.core.errors import Lwl2Error

from .config import TrainConfig, WaeConfig, model_config_from_dict
from .wae import build_model

CHECKPOINT_SCHEMA_VERSION = 1
_KEYS = ("schema_version", "method", "robot", "joint_names", "model_config", "train_config", "statistics", "dims",
         "state_dicts", "step", "metrics")


class CheckpointError(Lwl2Error):
    """A missing, unreadable or corrupt checkpoint file."""


class CheckpointMismatchError(CheckpointError):
    """A checkpoint of another schema version, robot or joint list than expected."""


@dataclass
class Checkpoint:
    """Everything needed to rebuild a trained model and to say where it came from."""

    method: str  # "lwl2" | "ale"
    robot: str
    joint_names: list[str]
    model_config: dict
    train_config: dict
    statistics: dict  # FeatureStats dicts: "human_features", "robot_q"
    dims: dict  # {"human": 15, "robot": n}
    state_dicts: dict  # "model", and "optimizer_gen" / "optimizer_disc" when saved for resuming
    step: int
    metrics: dict = field(default_factory=dict)  # includes best_step, best cross_rad, final held-out errors
    schema_version: int = CHECKPOINT_SCHEMA_VERSION

    def config(self) -> WaeConfig:
        return model_config_from_dict(self.model_config)

    def training_config(self) -> TrainConfig:
        return TrainConfig.from_dict(self.train_config)

    def build_model(self) -> nn.Module:
        """The model with the checkpoint's weights, in eval mode."""
        model = build_model(self.dims["human"], self.dims["robot"], self.config())
        try:
            model.load_state_dict(self.state_dicts["model"])
        except (RuntimeError, KeyError) as err:
            raise CheckpointError(f"checkpoint weights do not fit a {self.method} model with config "
                                  f"{self.model_config}: {err}") from None
        return model.eval()


def save_checkpoint(ckpt: Checkpoint, path: Path) -> Path:
    """Write atomically: temp file in the same folder, fsync, rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as fh:
        torch.save(asdict(ckpt), fh)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def load_checkpoint(path: Path, robot: str | None = None, joint_names: list[str] | tuple[str, ...] | None = None
                    ) -> Checkpoint:
    """Read a checkpoint; CheckpointError when unreadable, CheckpointMismatchError for another
    schema version, robot or joint list."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint file not found: {path}")
    try:
        doc = torch.load(path, map_location="cpu", weights_only=True)
    except (RuntimeError, EOFError, OSError, ValueError, pickle.UnpicklingError, zipfile.BadZipFile) as err:
        raise CheckpointError(f"{path}: corrupt or truncated checkpoint ({type(err).__name__}: {err})") from None
    if not isinstance(doc, dict):
        raise CheckpointError(f"{path}: not a checkpoint (a {type(doc).__name__}, expected a dict)")
    version = doc.get("schema_version")
    if version != CHECKPOINT_SCHEMA_VERSION:
        raise CheckpointMismatchError(f"{path}: checkpoint schema version {version!r}, this lwl2_ros reads "
                                      f"version {CHECKPOINT_SCHEMA_VERSION}; retrain with `lwl2 train`")
    missing = [k for k in _KEYS if k not in doc]
    if missing:
        raise CheckpointError(f"{path}: checkpoint lacks {missing}")
    ckpt = Checkpoint(**{k: doc[k] for k in _KEYS})
    if robot is not None and ckpt.robot != robot:
        raise CheckpointMismatchError(f"{path}: checkpoint is for robot {ckpt.robot!r}, not {robot!r}")
    if joint_names is not None and list(ckpt.joint_names) != list(joint_names):
        raise CheckpointMismatchError(f"{path}: checkpoint joints {list(ckpt.joint_names)} differ from "
                                      f"{list(joint_names)}")
    return ckpt
