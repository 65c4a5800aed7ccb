"""The retargeting methods that `lwl2 evaluate` and `lwl2 bench retarget` compare on the same clips.

Each turns a clip into a command stream at the control rate:
- `lwl2`: the streaming retargeter (ONNX encoder → LWL² lookup with the largest feasible k → refinement
  towards the frame's joint-of-interest targets, kept when feasible → straight-line or pose-graph
  transitions → limited, checked commands);
- `decoder`: the WAE's own decoder output P_r(Q_h(x)) (no k-NN, no checks);
- `ale`: the ALE baseline's decoder output (no checks);
- `ik`: the IK retargeter (per frame, made collision-free by `resolve`).
The baselines go through the same velocity/acceleration limiter, without the feasibility gate, so
their collisions are counted instead of prevented.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lwl2_ros.core.collision.capsules import CapsuleModel
from lwl2_ros.core.collision.exact_collision import CoalExactChecker
from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.retarget.features import pose_features
from lwl2_ros.core.retarget.joi_refine import (
    DEFAULT_REFINE_BOX,
    DEFAULT_REFINE_ITERATIONS,
    DEFAULT_REFINE_POSTURE,
    JoiRefiner,
)
from lwl2_ros.core.retarget.lwl2_lookup import DEFAULT_K_MAX, DEFAULT_KNN_EPS, Lwl2Lookup, PoseBank
from lwl2_ros.core.retarget.pose_graph import PoseGraph
from lwl2_ros.core.retarget.streaming import StreamingRetargeter
from lwl2_ros.core.robot.ik import IkRetargeter
from lwl2_ros.core.robot.kinematics import RobotKinematics
from lwl2_ros.core.safety.command_stream import CommandLimiter
from lwl2_ros.core.safety.feasibility import FeasibilityChecker

METHODS = ("lwl2", "ale", "decoder", "ik")


@dataclass
class Robot:
    """Everything built once per robot."""

    kin: RobotKinematics
    caps: CapsuleModel
    exact: CoalExactChecker
    checker: FeasibilityChecker

    @classmethod
    def load(cls, name: str) -> Robot:
        kin = RobotKinematics(name)
        caps = CapsuleModel(kin)
        exact = CoalExactChecker(kin, caps.urdf)
        return cls(kin, caps, exact, FeasibilityChecker(kin, caps, exact))


@dataclass
class Stream:
    """A method's output on one clip: commands at the control rate and per-frame compute times."""

    commands: np.ndarray  # (F, n)
    frame_of_tick: np.ndarray  # (F,) index of the mocap frame each command follows
    frame_seconds: np.ndarray  # (T,) compute per mocap frame
    held: int = 0
    velocities: np.ndarray | None = None  # (F, n) the limiter's velocity of each command [rad/s]


def model_folder(robot: str, method: str, models: Path | None) -> Path:
    """Where a method's trained model lives: `<models>/<method>` or the shipped `models/<robot>/<method>`."""
    if models is not None:
        return Path(models) / method
    from lwl2_ros.core.robot.robot_spec import load_robot

    return load_robot(robot).folder / method


def ticks_for(n_frames: int, fps: float, period: float) -> tuple[np.ndarray, np.ndarray]:
    """Control ticks over a clip and the mocap frame each follows (zero-order hold)."""
    ticks = np.arange(int(n_frames / fps / period)) * period
    return ticks, np.minimum((ticks * fps).astype(int), n_frames - 1)


def _limited(robot: Robot, frame_poses: np.ndarray, frame_of_tick: np.ndarray, check: bool
             ) -> tuple[np.ndarray, np.ndarray]:
    """Commands (F, n) and their velocities (F, n) following per-frame poses through the limiter, starting at
    the first frame's pose (the scores measure tracking, not the ramp from wherever the robot was)."""
    limiter = CommandLimiter(robot.checker, robot.kin.clip(frame_poses[0]), check=check)
    steps = [limiter.step(frame_poses[f]) for f in frame_of_tick]
    return np.array([c.q for c in steps]), np.array([c.v for c in steps])


class MethodRunner:
    """Runs one method on clips (keypoints, hips, targets already computed)."""

    def __init__(self, robot: Robot, method: str, models: Path | None = None, graph: bool = True,
                 k_max: int = DEFAULT_K_MAX, knn_eps: float = DEFAULT_KNN_EPS,
                 refine_iterations: int = DEFAULT_REFINE_ITERATIONS, refine_posture: float = DEFAULT_REFINE_POSTURE,
                 refine_box: float = DEFAULT_REFINE_BOX, **lookup: object):
        if method not in METHODS:
            raise ConfigError(f"unknown method {method!r}; choices: {list(METHODS)}")
        self.robot, self.method = robot, method
        self.art = None
        self.graph = None
        if method in ("lwl2", "decoder", "ale"):
            from lwl2_ros.io.model_artifacts import load_model_folder

            folder = model_folder(robot.kin.spec.name, "ale" if method == "ale" else "lwl2", models)
            self.art = load_model_folder(folder, robot=robot.kin)
            graph_file = folder / "pose_graph.npz"
            if method == "lwl2" and graph and graph_file.is_file():
                self.graph = PoseGraph.load(graph_file, robot.checker)
        if method == "lwl2":
            self.bank = PoseBank(self.art.bank_q.astype(float), self.art.bank_z.astype(float), robot.checker)
            self.lookup = Lwl2Lookup(self.bank, robot.checker, k_max=k_max, knn_eps=knn_eps, **lookup)
            self.refiner = JoiRefiner(robot.checker, refine_iterations, refine_posture, refine_box)

    def run(self, keypoints: np.ndarray, hips: np.ndarray | None, targets: np.ndarray, fps: float) -> Stream:
        kin = self.robot.kin
        period = kin.spec.control_period_s
        _, frame_of_tick = ticks_for(len(keypoints), fps, period)
        n_frames = len(keypoints)
        seconds = np.zeros(n_frames)
        if self.method == "ik":
            t0 = time.perf_counter()
            res = IkRetargeter(kin, self.robot.caps, self.robot.exact).retarget(targets, fps=fps)
            seconds[:] = (time.perf_counter() - t0) / n_frames
            commands, velocities = _limited(self.robot, res.q, frame_of_tick, check=False)
            return Stream(commands, frame_of_tick, seconds, velocities=velocities)
        if self.method in ("decoder", "ale"):
            feats = pose_features(keypoints, hips)  # (T, 15)
            poses = np.empty((n_frames, kin.n))
            for t in range(n_frames):
                t0 = time.perf_counter()
                poses[t] = kin.clip(self.art.decode_robot(self.art.encode_human(feats[t:t + 1]))[0])
                seconds[t] = time.perf_counter() - t0
            commands, velocities = _limited(self.robot, poses, frame_of_tick, check=False)
            return Stream(commands, frame_of_tick, seconds, velocities=velocities)
        first = pose_features(keypoints[:1], None if hips is None else hips[:1])
        start = self.lookup.query(self.art.encode_human(first)[0]).q  # begin at the first frame's pose
        stream = StreamingRetargeter(self.robot.checker, self.lookup, self.art.encode_human, self.graph, q0=start,
                                     refiner=self.refiner)
        commands = np.empty((len(frame_of_tick), kin.n))
        velocities = np.empty_like(commands)
        last, target_frame, held = -1, -1, 0  # the frame last seen; the frame of the current target
        for k, f in enumerate(frame_of_tick):
            if f != last:
                t0 = time.perf_counter()
                frame = stream.on_frame(keypoints[f], None if hips is None else hips[f],
                                        None if target_frame < 0 else (f - target_frame) / fps)
                seconds[f] = time.perf_counter() - t0
                last = f
                if frame.accepted:  # (a refused frame keeps the target, and the time since its frame runs on)
                    target_frame = f
            cmd = stream.tick()
            commands[k], velocities[k] = cmd.q, cmd.v
            held += cmd.held
        return Stream(commands, frame_of_tick, seconds, held, velocities)
