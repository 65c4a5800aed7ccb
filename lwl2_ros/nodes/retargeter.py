"""retargeter: `/mocap/skeleton` (PoseArray) → `/lwl2/target` (sensor_msgs/JointState).

The header stamp of each target is the skeleton's stamp; the names are the robot's controlled joints.
Methods (parameter `method`):
- `lwl2`: 15-D features → the exported mocap encoder (onnxruntime) → LWL² look-up in the pose bank
  (`fit` linear: the locally weighted linear fit over `k_fit` neighbours when feasible; then, as with
  `fit` average, the largest feasible k ≤ `k_max`) → up to `refine_iterations` Gauss–Newton steps towards the
  frame's joint-of-interest targets (DESIGN §4), within `refine_box` × velocity limits × the interval since the
  last target, kept only when the refined pose is feasible. The model folder is `model_dir` (default
  `models/<robot>/lwl2`, relative paths resolved against the package's models folders).
- `ik`: the IK retargeter on the targets of DESIGN §4 (no model needed; the evaluation baseline),
  warm-started from the previous target, pushed out of collision by `resolve` when needed.

Model integrity, fail loud: a model folder whose files do not match their checksums, that is corrupt, for another
robot or for another safety model stops the node with the error (`io/model_artifacts.py`). `fallback_to_ik`
(default false) only covers a model folder that does not exist at all: the ik method then runs, and says so.

Stamps cannot steer: frames are processed in arrival order and every frame that passes the checks gives a target;
the header stamp is carried to the target for latency measurement. A stamp that is not after the previous frame's,
jumps ahead by more than `stamp_reset_s`, or lies more than `future_stamp_s` ahead of this node's clock is counted
(`stamp` on /diagnostics, `odd_stamps` in the status) and the frame is used all the same. The interval that bounds
the refinement is the stamp interval when it is positive and at most `stamp_reset_s`, else the arrival interval.

Plausibility (`core/robot/plausibility.py`, read-only parameters `plausibility.*` and `allowed_frame_ids`): a frame
whose frame_id is not allowed, or whose bones, body scale, left/right symmetry or distance from the frame origin are
implausible for a human, is refused (`implausible` on /diagnostics, with the reason).

Joint names: parameter `skeleton.joints` when set, else the latched `/mocap/skeleton_info` JSON;
`skeleton.keypoints` (7 names, KEYPOINTS order) maps them, default: the info's keypoints or the KEYPOINTS
names themselves. A refused frame (NaN, missing joints, wrong array length, implausible, no joint names) is logged,
reported on `/diagnostics` and produces no target: the planner keeps the last.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseArray
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.retarget.joi_refine import DEFAULT_REFINE_BOX, DEFAULT_REFINE_ITERATIONS, DEFAULT_REFINE_POSTURE
from lwl2_ros.core.retarget.lwl2_lookup import (
    DEFAULT_FIT,
    DEFAULT_K_FIT,
    DEFAULT_K_MAX,
    DEFAULT_KNN_EPS,
    DEFAULT_RIDGE,
    FITS,
)
from lwl2_ros.core.robot.plausibility import (
    DEFAULT_BOUNDS,
    DEFAULT_FRAME_IDS,
    PlausibilityBounds,
    frame_id_problem,
    why_implausible,
)
from lwl2_ros.core.robot.skeleton import KEYPOINTS

from .cdr import read_pose_array
from .diagnostics import ERROR, OK, WARN, Reporter
from .errors import NodeConfigError, NodeInputError
from .messages import JointMap, frame_stamp, steady_clock
from .params import Param, Params, diagnostics_period_param, robot_param
from .robot_models import RobotModels
from .skeleton_input import SkeletonInputNode, skeleton_name_params
from .spin import spin_nodes
from .topics import LATCHED_QOS, PIPELINE_QOS, SKELETON, SKELETON_INFO, TARGET

METHODS = ("lwl2", "ik")


class RetargetError(Lwl2Error):
    """A frame that gives no safe target (degenerate skeleton, unresolvable collision, bad latent code)."""


class IkMethod:
    """Per-frame IK on the DESIGN §4 targets, warm-started, made collision-free with `resolve`."""

    name = "ik"

    def __init__(self, models: RobotModels):
        from lwl2_ros.core.robot.ik import IkRetargeter
        from lwl2_ros.core.robot.targets import TargetBuilder

        self.models = models
        self.builder = TargetBuilder(models.kin)
        self.ik = IkRetargeter(models.kin, models.caps, models.exact)
        self.q_prev = models.kin.neutral()

    def __call__(self, kp: np.ndarray, hips: np.ndarray | None,
                 dt: float | None) -> tuple[np.ndarray, int, float, bool]:
        """(q (n,), k (0: not a look-up), capsule clearance [m], refined (never: the IK is the method)) of
        (7, 3) keypoints and (2, 3) hips (`dt` unused: the IK is warm-started from the last solution)."""
        from lwl2_ros.core.collision.resolve import resolve

        m = self.models
        targets = self.builder.targets(kp[None], None if hips is None else hips[None])[0]  # (6, 3)
        if not np.all(np.isfinite(targets)):
            raise RetargetError("degenerate skeleton (coincident joints): no IK targets")
        q = self.ik.solve(targets, self.q_prev)
        if not m.checker.is_feasible(q):
            q = resolve(m.caps, q, m.exact).q  # raises ResolveError (an Lwl2Error) when it cannot
            if not m.checker.is_feasible(q):
                raise RetargetError("IK pose collides and resolve did not make it feasible")
        self.q_prev = q
        return q, 0, float(m.caps.min_distance(q)[0]), False


class Lwl2Method:
    """Encoder + LWL² look-up in the pose bank of a trained model folder (`FrameRetargeter`, the streaming
    retargeter's own per-frame chain)."""

    name = "lwl2"

    def __init__(self, models: RobotModels, folder: Path, k_max: int, kernel: str, knn_eps: float,
                 fit: str, k_fit: int, ridge: float, refine_iterations: int, refine_posture: float,
                 refine_box: float):
        from lwl2_ros.core.retarget.frame_retarget import FrameRetargeter
        from lwl2_ros.core.retarget.joi_refine import JoiRefiner
        from lwl2_ros.core.retarget.lwl2_lookup import Lwl2Lookup, PoseBank
        from lwl2_ros.io.model_artifacts import load_model_folder

        self.art = load_model_folder(folder, robot=models.kin)
        self.bank = PoseBank(self.art.bank_q, self.art.bank_z, models.checker)
        self.lookup = Lwl2Lookup(self.bank, models.checker, k_max=min(k_max, self.bank.size), kernel=kernel,
                                  knn_eps=knn_eps, fit=fit, k_fit=k_fit, ridge=ridge)
        self.refiner = JoiRefiner(models.checker, refine_iterations, refine_posture, refine_box)
        self.frames = FrameRetargeter(self.lookup, self.art.encode_human, self.refiner)
        self.last_q: np.ndarray | None = None  # the last target, which the next refined one stays near

    def __call__(self, kp: np.ndarray, hips: np.ndarray | None,
                 dt: float | None) -> tuple[np.ndarray, int, float, bool]:
        """(q, k, clearance, refined: q is the refined look-up answer) of one frame; `dt` [s] since the last
        target's frame (None: a new stream, no bound). Raises `FrameError` (an Lwl2Error) for a bad frame."""
        found = self.frames(kp, hips, self.last_q if dt is not None else None, dt)
        self.last_q = found.q
        return found.q, found.k, float(found.min_distance), found.refined


def model_folder(value: str, robot_folder: Path) -> Path:
    """Parameter `model_dir`: "" = `<robot folder>/lwl2`; relative paths are tried against the models folders."""
    if not value:
        return robot_folder / "lwl2"
    p = Path(value)
    if p.is_absolute() or p.exists():
        return p
    from lwl2_ros.core.robot.robot_spec import models_dirs

    for d in models_dirs():
        if (d / p).exists():
            return d / p
    return p


class Retargeter(SkeletonInputNode):
    """Skeleton frames in, feasible joint targets out."""

    def __init__(self, **kwargs):
        super().__init__("retargeter", **kwargs)
        self.params = Params(self, PARAMETERS, cross_check=_names_agree, on_change=self._names_changed)
        p = self.params
        values = {k: p[f"plausibility.{k}"] for k in PlausibilityBounds.names()}
        # (parameter values: ranges as lists; PlausibilityBounds checks every one)
        bounds: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in values.items()}
        self.bounds = PlausibilityBounds(**bounds)
        self.allowed_frame_ids = tuple(p["allowed_frame_ids"])
        self.models = RobotModels.load(p["robot"])
        self.joints = JointMap(self.models.kin.joint_names)
        self.report = Reporter(self, hardware_id=self.models.kin.spec.name)
        self.method = self._make_method()
        self._init_skeleton_names()
        self.last_ns: int | None = None  # stamp [ns] of the last frame that gave a target
        self.last_arrival: float | None = None  # its arrival [s, steady clock]
        self.frames = self.targets = 0
        self._window: list[tuple[float, int, float, bool]] = []  # (latency s, k, clearance m, refined) since the
        # last status
        self.pub = self.create_publisher(JointState, TARGET, PIPELINE_QOS)
        self.create_subscription(String, SKELETON_INFO, self._on_info, LATCHED_QOS)
        # raw: the CDR bytes are read straight into numpy (cdr.py), without building a Pose object per joint
        self.create_subscription(PoseArray, SKELETON, self._on_frame, PIPELINE_QOS, raw=True)
        self.create_timer(p["diagnostics_period_s"], self._diagnose, clock=steady_clock())
        self.get_logger().info(f"method {self.method.name} for robot {self.models.kin.spec.name}; skeleton frames "
                               f"{list(self.allowed_frame_ids)}")

    def _make_method(self):
        p = self.params
        if p["method"] == "ik":
            return IkMethod(self.models)
        from lwl2_ros.io.model_artifacts import ModelFolderMissingError

        folder = model_folder(p["model_dir"], self.models.kin.spec.folder)
        try:
            return Lwl2Method(self.models, folder, p["k_max"], p["kernel"], p["knn_eps"], p["fit"], p["k_fit"],
                              p["ridge"], p["refine_iterations"], p["refine_posture"], p["refine_box"])
        except ModelFolderMissingError as err:
            if not p["fallback_to_ik"]:
                raise NodeConfigError(f"retargeter: no lwl2 model: {err} (or set fallback_to_ik: true, or method: "
                                      "ik)") from None
            self.report.problem("model", f"no lwl2 model ({err}); using the ik method (fallback_to_ik)", level=WARN)
            return IkMethod(self.models)
        except Lwl2Error as err:  # an integrity error: never replaced by another method
            raise NodeConfigError(f"retargeter: the lwl2 model {folder} cannot be used: {err}") from None

    # ------------------------------------------------------------------ frames
    def _on_frame(self, raw: bytes) -> None:
        """One skeleton frame, as the serialized PoseArray of the raw subscription."""
        t0 = time.perf_counter()
        self.frames += 1
        try:
            frame = read_pose_array(raw)
        except NodeInputError as err:
            self.report.problem("bad_frame", f"{err}: no target (the last one is kept)")
            return
        (stamp, ns), frame_id = frame_stamp(frame), frame.frame_id
        why = frame_id_problem(frame_id, self.allowed_frame_ids)
        if why is not None:
            self.report.problem("implausible", f"{why}: frame dropped (the last target is kept)")
            return
        if self.map is None:
            self.report.problem("joint_names", self.map_error or "no skeleton joint names yet")
            return
        arrival = t0  # (perf_counter: monotonic)
        try:
            kp, hips = self.map.read(frame.positions)
            why = why_implausible(kp, hips, self.bounds)
            if why is not None:
                self.report.problem("implausible", f"{why}: frame dropped (the last target is kept)")
                return
            dt = self._interval(ns, arrival)
            q, k, clearance, refined = self.method(kp, hips, dt)
        except (NodeInputError, Lwl2Error) as err:
            self.report.problem("bad_frame", f"{err}: no target (the last one is kept)")
            return
        except Exception as err:  # never die on input: report and keep the last target
            self.report.problem("internal", f"{type(err).__name__}: {err}", level=ERROR)
            return
        if q.shape != (self.joints.n,) or not np.isfinite(q).all():
            self.report.problem("bad_target", "method returned a non-finite pose: no target", level=ERROR)
            return
        self.last_ns, self.last_arrival = ns, arrival
        self.pub.publish(self.joints.cdr(q, stamp=stamp, frame_id=frame_id))  # serialized: no message built
        self.targets += 1
        self._window.append((time.perf_counter() - t0, k, clearance, refined))

    def _interval(self, ns: int, arrival: float) -> float | None:
        """The interval [s] since the last target's frame that bounds the refinement (None: a new stream): the stamp
        interval when it is positive and at most `stamp_reset_s`, else the arrival interval. A frame with an odd stamp
        is counted once (`stamp`); it is used all the same."""
        reset, ahead = self.params["stamp_reset_s"], self.params["future_stamp_s"]
        odd = []
        early = (ns - self.get_clock().now().nanoseconds) / 1e9
        if early > ahead:
            odd.append(f"{early:.3f} s ahead of this node's clock")
        dt = None
        if self.last_ns is not None:
            step = (ns - self.last_ns) / 1e9
            if 0 < step and (reset <= 0 or step <= reset):
                dt = step
            elif step <= 0 and reset > 0 and -step > reset:
                self.get_logger().info("skeleton stamps jumped back: a new stream")
                odd.append(f"{-step:.3f} s before the last target's (a new stream)")
            else:
                odd.append(f"{step:+.3f} s from the last target's")
                assert self.last_arrival is not None  # set with last_ns
                dt = max(arrival - self.last_arrival, 1e-6)
        if odd:
            self.report.note("stamp", f"stamp {ns / 1e9:.6f} s is {'; '.join(odd)}: the frame is used in arrival order")
        return dt

    def _diagnose(self) -> None:
        w, self._window = self._window, []
        values = {"method": self.method.name, "frames": self.frames, "targets": self.targets,
                  "rejected": sum(self.report.counts.values()), "odd_stamps": self.report.noted["stamp"]}
        values.update({f"rejected_{k}": v for k, v in self.report.counts.items()})
        if w:
            lat = np.array([x[0] for x in w]) * 1e3
            values.update({"latency_p50_ms": float(np.median(lat)), "latency_max_ms": float(lat.max()),
                           "k": w[-1][1], "k_mean": float(np.mean([x[1] for x in w])),
                           "min_clearance_mm": float(min(x[2] for x in w) * 1e3),
                           "refined_share": float(np.mean([x[3] for x in w])),
                           "clearance_mm": float(w[-1][2] * 1e3)})
        message = "retargeting" if w else ("waiting for skeleton frames" if self.map else
                                           (self.map_error or "no joint names"))
        self.report.status(OK if self.map else WARN, message, values)


def _bound_params() -> list[Param]:
    """`plausibility.<bound>` parameters, read-only, defaults from `core.plausibility.DEFAULT_BOUNDS`."""
    out = []
    for name in PlausibilityBounds.names():
        default = getattr(DEFAULT_BOUNDS, name)
        if isinstance(default, tuple):
            out.append(Param(f"plausibility.{name}", [float(v) for v in default], f"[low, high] of a plausible "
                             f"human's {name.replace('_', ' ')}", low=0.0, check=_range(name), read_only=True))
        else:
            out.append(Param(f"plausibility.{name}", float(default), f"plausible human: {name.replace('_', ' ')}",
                             low=1.0 if name == "left_right_ratio" else 1e-6, high=1e9, read_only=True))
    return out


def _range(name: str):
    def check(value: list[float]) -> str | None:
        v = list(value)
        return None if len(v) == 2 and v[0] < v[1] else f"plausibility.{name} needs [low, high], low < high: {v}"
    return check








def _names_agree(values: dict) -> str | None:
    joints, keypoints = values.get("skeleton.joints") or [], values.get("skeleton.keypoints") or []
    if joints:
        unknown = sorted(set(keypoints or KEYPOINTS) - set(joints))
        if unknown:
            return (f"skeleton.keypoints names unknown joint names {unknown}; skeleton.joints: {joints}"
                    if keypoints else f"skeleton.joints lacks the keypoints {unknown}; set skeleton.keypoints")
    return None


PARAMETERS: tuple[Param, ...] = (
    robot_param(),
    Param("method", "lwl2", "retargeting method", choices=METHODS, read_only=True),
    Param("model_dir", "", "trained model folder ('' = models/<robot>/lwl2)", read_only=True),
    Param("fallback_to_ik", False, "use the ik method when the lwl2 model folder does not exist (never when "
          "a model file fails its integrity check: that stops the node)", read_only=True),
    Param("k_max", DEFAULT_K_MAX, "K: largest number of blended neighbours tried", low=1, high=16,
          read_only=True),
    Param("kernel", "inverse_distance", "neighbour weights", choices=("inverse_distance", "gaussian",
                                                                       "uniform"), read_only=True),
    Param("knn_eps", DEFAULT_KNN_EPS, "approximate k-NN: neighbours at most (1 + eps) times farther than "
          "the exact ones (0 = exact)", low=0.0, high=10.0, read_only=True),
    Param("fit", DEFAULT_FIT, "average: the paper's weighted averages (k = K..1); linear: first a "
          "locally weighted linear fit over k_fit neighbours, then the averages", choices=FITS,
          read_only=True),
    Param("k_fit", DEFAULT_K_FIT, "neighbours of the linear fit", low=2, high=256, read_only=True),
    Param("ridge", DEFAULT_RIDGE, "slope regularisation of the linear fit", low=1e-9, high=1e3,
          read_only=True),
    Param("refine_iterations", DEFAULT_REFINE_ITERATIONS, "most Gauss-Newton steps of the LWL² pose towards "
          "the frame's joint-of-interest targets (fewer once a step no longer helps), kept when feasible "
          "(0 = the look-up alone)", low=0, high=20, read_only=True),
    Param("refine_posture", DEFAULT_REFINE_POSTURE, "weight pulling the refinement back to the LWL² "
          "pose", low=0.0, high=1e3, read_only=True),
    Param("refine_box", DEFAULT_REFINE_BOX, "the refined target stays within refine_box x velocity "
          "limits x the time since the last target's frame of it (0 = no bound)", low=0.0, high=100.0,
          read_only=True),
    *skeleton_name_params("the facing direction, used when present"),
    Param("stamp_reset_s", 1.0, "a stamp this much older than the last starts a new stream (0 = never); "
          "a stamp interval above it is odd (stamps never order or drop frames)", low=0.0, high=3600.0,
          read_only=True),
    Param("future_stamp_s", 0.5, "a stamp this far ahead of this node's clock is counted as odd [s]",
          low=0.0, high=3600.0, read_only=True),
    Param("allowed_frame_ids", list(DEFAULT_FRAME_IDS), "header frame_ids a skeleton may have (z up)",
          read_only=True),
    *_bound_params(),
    diagnostics_period_param(),
)
"""The retargeter node\'s parameters, the one place their defaults are written (see `param_files.py`)."""


def main(args: list[str] | None = None) -> None:
    spin_nodes([Retargeter], "retargeter", args)


if __name__ == "__main__":
    main()
