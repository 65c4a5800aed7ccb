"""Training data from the dataset store: z-scored arrays, held-out splits and mini-batch samplers (numpy only).

Domains: "human" = 15-D pose features of the mocap domain set, "robot" = joint angles of the robot domain set;
the glue set pairs human features with retargeted robot poses: the clip frames (paired stage) and, when
the store has them, IK-retargeted human arm model samples (model_pairs stage). Only clip pairs are held out,
by blocks of consecutive frames of a clip (neighbouring frames are near duplicates); domain rows at random.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lwl2_ros.core.data.ladpp import LadppBatchSampler
from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.retarget.features import FeatureStats
from lwl2_ros.io.dataset_store import DatasetError, DatasetStore

from .config import TrainConfig


@dataclass
class TrainData:
    """Raw arrays (float64) with their statistics and splits; `z(...)` gives z-scored float32 copies."""

    robot: str
    joint_names: tuple[str, ...]
    stats: dict[str, FeatureStats]  # "human_features" (15,), "robot_q" (n,)
    paired_human: np.ndarray  # (N, 15)
    paired_robot: np.ndarray  # (N, n)
    paired_clip: np.ndarray  # (N,) int
    paired_frame: np.ndarray  # (N,) int
    paired_generated: np.ndarray  # (N,) bool: True for model pairs (generated poses), never held out
    robot_q: np.ndarray  # (M, n) robot domain poses (the pose bank)
    human: np.ndarray  # (K, 15) mocap domain features
    dataset_manifest: dict

    @classmethod
    def from_store(cls, store: DatasetStore) -> TrainData:
        """Load the three stages and the statistics; DatasetError telling how to build a missing store."""
        hint = f"build it with `lwl2 dataset build --robot {store.robot} --store {store.root}`"
        if not store.manifest_path.is_file():
            raise DatasetError(f"no dataset for robot {store.robot!r} in {store.folder}; {hint}")
        manifest = store.manifest()
        if "statistics" not in manifest or "joints" not in manifest:
            raise DatasetError(f"dataset {store.folder} is incomplete (no statistics); {hint}")
        paired = store.load_stage("paired")
        robot = store.load_stage("robot_domain")
        mocap = store.load_stage("mocap_domain")
        stats = {k: FeatureStats.from_dict(manifest["statistics"][k]) for k in ("human_features", "robot_q")}
        model = store.load_stage("model_pairs") if "model_pairs" in manifest["stages"] else None
        n_model = 0 if model is None else len(model["robot_q"])
        human, robot_q = paired["human_features"], paired["robot_q"]
        clip, frame = paired["clip"], paired["frame"]
        if n_model:
            human, robot_q = np.vstack([human, model["human_features"]]), np.vstack([robot_q, model["robot_q"]])
            clip = np.concatenate([clip, np.full(n_model, int(clip.max(initial=-1)) + 1)])
            frame = np.concatenate([frame, np.arange(n_model)])
        generated = np.arange(len(robot_q)) >= len(paired["robot_q"])
        return cls(robot=store.robot, joint_names=tuple(manifest["joints"]), stats=stats,
                   paired_human=human, paired_robot=robot_q, paired_clip=clip, paired_frame=frame,
                   paired_generated=generated, robot_q=robot["robot_q"], human=mocap["human_features"],
                   dataset_manifest=manifest)

    def __post_init__(self) -> None:
        n = len(self.joint_names)
        checks = [("paired_human", self.paired_human, 15), ("human", self.human, 15),
                  ("paired_robot", self.paired_robot, n), ("robot_q", self.robot_q, n)]
        for name, arr, dim in checks:
            if arr.ndim != 2 or arr.shape[1] != dim or len(arr) == 0:
                raise DatasetError(f"training data {name}: expected a non-empty (rows, {dim}) array, got {arr.shape}")
            if not np.isfinite(arr).all():
                raise DatasetError(f"training data {name} has NaN or inf values")
        if len(self.paired_human) != len(self.paired_robot):
            raise DatasetError(f"glue set: {len(self.paired_human)} human rows but {len(self.paired_robot)} robot rows")
        if self.stats["robot_q"].mean.shape != (n,):
            raise DatasetError(f"robot_q statistics have {self.stats['robot_q'].mean.shape[0]} joints, not {n}")

    def z_human(self, x: np.ndarray) -> np.ndarray:
        return self.stats["human_features"].apply(x).astype(np.float32)

    def z_robot(self, q: np.ndarray) -> np.ndarray:
        return self.stats["robot_q"].apply(q).astype(np.float32)

    def sources(self) -> dict:
        """Data sources and licenses from the dataset manifest (for model manifests)."""
        paired = self.dataset_manifest.get("stages", {}).get("paired", {})
        return {"robot": self.robot, "clips": [c.get("source") for c in paired.get("clips", [])],
                "licenses": paired.get("licenses", []),
                "counts": {s: e.get("counts", {}) for s, e in self.dataset_manifest.get("stages", {}).items()},
                "stage_keys": {s: e.get("key") for s, e in self.dataset_manifest.get("stages", {}).items()}}


@dataclass
class Splits:
    """Index arrays of the training and held-out rows of each set."""

    paired_train: np.ndarray
    paired_val: np.ndarray
    robot_train: np.ndarray
    robot_val: np.ndarray
    human_train: np.ndarray
    human_val: np.ndarray


def make_splits(data: TrainData, cfg: TrainConfig) -> Splits:
    """Seeded held-out splits: glue pairs by (clip, frame // block) blocks, domain rows at random."""
    rng = np.random.default_rng([cfg.seed, 7])
    clip_rows = np.flatnonzero(~data.paired_generated)  # only clip pairs are held out
    frame_block = data.paired_frame[clip_rows].astype(np.int64) // cfg.holdout_block_frames
    blocks = data.paired_clip[clip_rows].astype(np.int64) * 1_000_003 + frame_block  # one id per (clip, block)
    ids, inverse = np.unique(blocks, return_inverse=True)
    order = rng.permutation(len(ids))
    n_pairs = len(blocks)
    val_blocks: list[int] = []
    counts = np.bincount(inverse, minlength=len(ids))
    held = 0
    for b in order:
        if held >= cfg.holdout_fraction * n_pairs or held + counts[b] >= n_pairs:
            break
        val_blocks.append(b)
        held += counts[b]
    is_val = np.zeros(len(data.paired_generated), dtype=bool)
    is_val[clip_rows] = np.isin(inverse, val_blocks)

    def domain(n: int) -> tuple[np.ndarray, np.ndarray]:
        k = min(cfg.domain_holdout, n // 10)
        perm = rng.permutation(n)
        return np.sort(perm[k:]), np.sort(perm[:k])

    robot_train, robot_val = domain(len(data.robot_q))
    human_train, human_val = domain(len(data.human))
    return Splits(np.flatnonzero(~is_val), np.flatnonzero(is_val), robot_train, robot_val, human_train, human_val)


class RandomBatches:
    """Uniform mini-batches of `rows` (without replacement within a batch when there are enough rows)."""

    def __init__(self, rows: np.ndarray, batch_size: int):
        if len(rows) == 0:
            raise ConfigError("cannot draw mini-batches from an empty set")
        self.rows, self.batch_size = rows, int(batch_size)
        self.calls = 0

    def batch(self, rng: np.random.Generator) -> np.ndarray:
        self.calls += 1
        replace = self.batch_size > len(self.rows)
        return self.rows[rng.choice(len(self.rows), self.batch_size, replace=replace)]


class MixedBatches:
    """Glue mini-batches with a fixed share from a second set of rows (generated model pairs)."""

    def __init__(self, rows: np.ndarray, other_rows: np.ndarray, batch_size: int, other_fraction: float):
        n_other = int(round(batch_size * other_fraction)) if len(other_rows) else 0
        if len(rows) == 0:
            n_other = batch_size
        self.parts = [RandomBatches(r, n) for r, n in ((rows, batch_size - n_other), (other_rows, n_other)) if n > 0]
        self.calls = 0

    def batch(self, rng: np.random.Generator) -> np.ndarray:
        self.calls += 1
        return np.concatenate([p.batch(rng) for p in self.parts])


class LadppBatches:
    """LA-DPP mini-batches (`LadppBatchSampler`) over the `rows` of a set, features (len(rows), D)."""

    def __init__(self, rows: np.ndarray, features: np.ndarray, batch_size: int, cfg: TrainConfig, salt: int):
        if len(rows) == 0:
            raise ConfigError("cannot draw mini-batches from an empty set")
        self.rows = rows
        self.sampler = LadppBatchSampler(features, min(int(batch_size), len(rows)), oversample=cfg.ladpp_oversample,
                                         beta=cfg.ladpp_beta, seed=cfg.seed + salt)
        self.calls = 0

    def batch(self, rng: np.random.Generator) -> np.ndarray:
        self.calls += 1
        return self.rows[self.sampler.batch(rng)]


def robot_ladpp_features(data: TrainData, rows: np.ndarray, kind: str) -> np.ndarray:
    """(len(rows), D) features of robot poses for LA-DPP: eq. 14 hand poses ("hands", D = 14) or q ("q")."""
    if kind == "q":
        return data.robot_q[rows]
    if kind == "hands":
        from lwl2_ros.core.retarget.pose_features import hand_pose_features
        from lwl2_ros.core.robot.kinematics import RobotKinematics

        return hand_pose_features(RobotKinematics(data.robot), data.robot_q[rows])
    raise ConfigError(f"LA-DPP robot features must be 'hands' or 'q', got {kind!r}")
