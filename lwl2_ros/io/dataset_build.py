"""`lwl2 dataset build`: the paired (glue) set, the robot domain set and the mocap domain set of one
robot, written stage by stage to the dataset store (paper §V-B, §V-C)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lwl2_ros.core.collision.capsules import CapsuleModel
from lwl2_ros.core.collision.exact_collision import CoalExactChecker
from lwl2_ros.core.data.augment import augment_poses
from lwl2_ros.core.data.human_arm_model import HumanArmModel
from lwl2_ros.core.retarget.features import FeatureStats, pose_features, robot_features, skeleton_hip_line
from lwl2_ros.core.robot.ik import IkRetargeter
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.robot.targets import TargetBuilder
from lwl2_ros.core.safety.feasibility import FeasibilityChecker

from .dataset_store import DatasetError, DatasetStore, settings_key
from .deepmimic import deepmimic_clips
from .mocap import load_clip

# progress(stage, total) -> advance(n): the CLI draws bars; tests pass None
ProgressFactory = Callable[[str, int], Callable[[int], None]]


@dataclass
class BuildSettings:
    """What to build. Clips default to every DeepMimic clip shipped in pybullet_data."""

    robot: str = "theo"
    clips: Sequence[str | Path] = field(default_factory=list)
    n_robot: int = 200_000
    n_human_model: int = 50_000
    seed: int = 0
    sigma: float = 0.35
    max_pair_error_m: float = 0.15  # paired frames whose IK error is larger are not used as glue
    n_model_pairs: int = 0  # human arm model samples also retargeted by IK into glue pairs (0: none)

    def sources(self) -> list[str]:
        return [str(c) for c in self.clips] or [str(p) for p in deepmimic_clips()]


def _noop(stage: str, total: int) -> Callable[[int], None]:
    return lambda n: None


def build_dataset(settings: BuildSettings, root: Path, force: bool = False,
                  progress: ProgressFactory | None = None, log: Callable[[str], None] = print) -> dict:
    """Build (or finish) the store for `settings.robot`; returns the manifest."""
    progress = progress or _noop
    kin = RobotKinematics(settings.robot)
    caps = CapsuleModel(kin)
    exact = CoalExactChecker(kin, caps.urdf)
    checker = FeasibilityChecker(kin, caps, exact)
    store = DatasetStore(root, kin.spec.name)
    if force and store.manifest_path.is_file():
        store.manifest_path.unlink()
    sources = settings.sources()
    if not sources:
        raise DatasetError("no mocap clips: pass BVH files, bags or DeepMimic clip names")

    paired_key = settings_key({"stage": "paired", "robot": kin.spec.name, "joints": kin.joint_names,
                               "clips": sources, "max_error": settings.max_pair_error_m})
    if store.has_stage("paired", paired_key):
        log("paired: up to date, skipped")
    else:
        _build_paired(store, paired_key, kin, caps, exact, sources, settings.max_pair_error_m, progress, log)
    paired = store.load_stage("paired")

    model_key = settings_key({"stage": "model_pairs", "robot": kin.spec.name, "joints": kin.joint_names,
                              "n": settings.n_model_pairs, "seed": settings.seed,
                              "max_error": settings.max_pair_error_m})
    if store.has_stage("model_pairs", model_key):
        log("model_pairs: up to date, skipped")
    else:
        _build_model_pairs(store, model_key, kin, caps, exact, settings, progress, log)
    model_pairs = store.load_stage("model_pairs")

    robot_settings = {"stage": "robot_domain", "paired": paired_key, "n": settings.n_robot, "seed": settings.seed,
                      "sigma": settings.sigma} | ({"model_pairs": model_key} if settings.n_model_pairs else {})
    robot_key = settings_key(robot_settings)
    if store.has_stage("robot_domain", robot_key):
        log("robot_domain: up to date, skipped")
    else:
        rng = np.random.default_rng(settings.seed)
        seeds = np.vstack([paired["robot_q"], model_pairs["robot_q"], kin.neutral()[None]])
        advance = progress("robot domain poses", settings.n_robot)
        qs = augment_poses(checker, seeds, settings.n_robot, rng, sigma=settings.sigma, progress=advance)
        feats = robot_features(kin.joi_positions_many(qs))
        store.write_stage("robot_domain", {"robot_q": qs, "robot_features": feats}, robot_key,
                          {"seed": settings.seed, "sigma": settings.sigma, "seeds": len(seeds),
                           "source": "augment: perturbed clip and model pair poses, kept if capsule- and exact-free"})
        log(f"robot_domain: {len(qs)} feasible poses")

    mocap_key = settings_key({"stage": "mocap_domain", "paired": paired_key, "n": settings.n_human_model,
                              "seed": settings.seed})
    if store.has_stage("mocap_domain", mocap_key):
        log("mocap_domain: up to date, skipped")
    else:
        advance = progress("human model poses", settings.n_human_model)
        model_kp = _model_keypoints(settings, settings.n_human_model)
        advance(settings.n_human_model)
        clip_feats = paired["all_human_features"]  # every clip frame, glue or not
        feats = np.vstack([clip_feats, pose_features(model_kp, HumanArmModel().hip_line(len(model_kp)))])
        origin = np.concatenate([np.zeros(len(clip_feats), int), np.ones(len(model_kp), int)])
        store.write_stage("mocap_domain", {"human_features": feats, "origin": origin}, mocap_key,
                          {"seed": settings.seed + 1, "origin_codes": {"0": "paired clip frames",
                                                                       "1": "human arm model samples"}})
        log(f"mocap_domain: {len(feats)} human poses ({len(model_kp)} from the human arm model)")

    robot = store.load_stage("robot_domain")
    mocap = store.load_stage("mocap_domain")
    stats = {
        "human_features": FeatureStats.fit(mocap["human_features"]).to_dict(),
        "robot_q": FeatureStats.fit(robot["robot_q"]).to_dict(),
        "robot_features": FeatureStats.fit(robot["robot_features"]).to_dict(),
    }
    store.update(statistics=stats, joints=list(kin.joint_names), seed=settings.seed)
    return store.manifest()


def _build_paired(store: DatasetStore, key: str, kin: RobotKinematics, caps: CapsuleModel,
                  exact: CoalExactChecker, sources: list[str], max_error: float, progress: ProgressFactory,
                  log: Callable[[str], None]) -> None:
    builder = TargetBuilder(kin)
    ik = IkRetargeter(kin, caps, exact)
    parts: dict[str, list[np.ndarray]] = {k: [] for k in ("human_features", "keypoints", "robot_q",
                                                          "robot_features", "clip", "frame", "ik_error")}
    clip_info = []
    skeletons = [load_clip(s) for s in sources]
    advance = progress("paired data (IK + resolve)", sum(s.n_frames for s in skeletons))
    for index, skel in enumerate(skeletons):
        kp = skel.keypoint_positions()  # (T, 7, 3)
        hips = skeleton_hip_line(skel)  # (T, 2, 3) or None: the heading comes from the hips when known
        finite = np.all(np.isfinite(kp), axis=(1, 2))
        if hips is not None:
            finite &= np.all(np.isfinite(hips), axis=(1, 2))
        good = np.flatnonzero(finite)
        kp, hips = kp[good], None if hips is None else hips[good]
        res = ik.retarget(builder.targets(kp, hips))
        advance(skel.n_frames)
        parts["human_features"].append(pose_features(kp, hips))
        parts["keypoints"].append(kp)
        parts["robot_q"].append(res.q)
        parts["robot_features"].append(robot_features(kin.joi_positions_many(res.q)))
        parts["clip"].append(np.full(len(kp), index))
        parts["frame"].append(good)
        parts["ik_error"].append(res.error_m)
        clip_info.append({"source": skel.source, "license": skel.license, "frames": int(skel.n_frames),
                          "fps": float(skel.fps), "dropped_nan_frames": int(skel.n_frames - len(good)),
                          "ik_error_mm": float(np.nanmean(res.error_m) * 1e3),
                          "ik_us_per_frame": res.seconds_per_frame * 1e6, "resolved_frames": int(res.resolved.sum())})
        log(f"  {Path(skel.source).name}: {len(kp)} frames, IK error {np.nanmean(res.error_m) * 1e3:.1f} mm")
    arrays = {k: np.concatenate(v) for k, v in parts.items()}
    keep = arrays["ik_error"] <= max_error
    if not keep.any():
        raise DatasetError(f"no paired frame has an IK error below {max_error} m; check the clips")
    arrays = {k: v[keep] for k, v in arrays.items()} | {"all_human_features": np.concatenate(parts["human_features"])}
    store.write_stage("paired", arrays, key, {"clips": clip_info, "max_ik_error_m": max_error,
                                              "dropped_for_ik_error": int((~keep).sum()),
                                              "licenses": sorted({c["license"] for c in clip_info})})
    log(f"paired: {int(keep.sum())} pairs from {len(clip_info)} clips "
        f"({int((~keep).sum())} frames with IK error > {max_error * 1e3:.0f} mm kept out of the glue)")


def _model_keypoints(settings: BuildSettings, n: int) -> np.ndarray:
    """(n, 7, 3) the first n human arm model samples of the build's seed (the same in both stages)."""
    return HumanArmModel().sample(max(n, settings.n_human_model), np.random.default_rng(settings.seed + 1))[:n]


def _build_model_pairs(store: DatasetStore, key: str, kin: RobotKinematics, caps: CapsuleModel,
                       exact: CoalExactChecker, settings: BuildSettings, progress: ProgressFactory,
                       log: Callable[[str], None]) -> None:
    """Glue pairs from generated human poses: the IK retargeter (the same one as for the clips) on human arm
    model samples, kept when the IK error is within `max_pair_error_m`. Generated, so free to redistribute."""
    n = settings.n_model_pairs
    n_robot = len(kin.joint_names)
    if n <= 0:
        store.write_stage("model_pairs", {"human_features": np.zeros((0, 15)), "robot_q": np.zeros((0, n_robot)),
                                          "ik_error": np.zeros(0), "sample": np.zeros(0, int)}, key, {"samples": 0})
        log("model_pairs: none asked for")
        return
    kp = _model_keypoints(settings, n)  # (n, 7, 3)
    hips = HumanArmModel().hip_line(n)  # (n, 2, 3)
    advance = progress("model pairs (IK + resolve)", n)
    ik = IkRetargeter(kin, caps, exact)
    targets = TargetBuilder(kin).targets(kp, hips)  # (n, 6, 3)
    q, error = ik.retarget_poses(targets, progress=lambda i, total: advance(1))  # (n, n_robot), (n,)
    keep = np.isfinite(error) & (error <= settings.max_pair_error_m)
    store.write_stage("model_pairs", {"human_features": pose_features(kp, hips)[keep], "robot_q": q[keep],
                                      "ik_error": error[keep], "sample": np.flatnonzero(keep)}, key,
                      {"samples": n, "seed": settings.seed + 1, "max_ik_error_m": settings.max_pair_error_m,
                       "source": "IK retargeting of human arm model samples", "license": "generated"})
    log(f"model_pairs: {int(keep.sum())} pairs from {n} human arm model samples "
        f"(IK error {np.nanmean(error) * 1e3:.1f} mm mean; {int((~keep).sum())} above "
        f"{settings.max_pair_error_m * 1e3:.0f} mm)")
