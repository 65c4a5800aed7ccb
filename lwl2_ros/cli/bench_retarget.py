"""`lwl2 bench retarget`: per-frame compute of the full streaming step (features, ONNX encode, k-NN, largest
feasible k, refinement, transition check and one checked command) on real clips, and of the IK retargeter's
whole per-frame work on the same frames (the frame's targets, the solve, the feasibility check, `resolve` when the
solution collides: `IkRetargeter.retarget`, as the `ik` method of `lwl2 evaluate` runs it), each with its time per
stage. The step runs natively where the extension is built (`LWL2_NATIVE=0`: the Python chain, for comparison).

Stages are timed by wrapping the production objects' own calls for the run (`StageClock`): a stage's time excludes
the stages called inside it, and `other` is the rest of the frame (the Python between the calls, the wrappers'
own ~0.3 µs per call), so the stages of a frame sum to its whole."""

from __future__ import annotations

import argparse
import contextlib
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from .common import add_lookup_arguments, add_robot_argument, console, lookup_options
from .speed_ref import SpeedRef

IMPLS = {  # what each `impl` of the rows runs
    "native": "StreamingRetargeter with the C++ extension (features and targets, the look-up after scipy's k-NN with "
              "its refinement, the line check, the limiter step and its check), onnxruntime encoder, scipy cKDTree",
    "python": "StreamingRetargeter in Python (LWL2_NATIVE=0) over coal/Pinocchio, onnxruntime, scipy cKDTree",
    "python+pinocchio": "IkRetargeter.retarget: damped least squares on Pinocchio Jacobians (numpy), the Python "
                        "coal check, resolve (numpy); targets by TargetBuilder.frame_targets",
}
OURS_STAGES = ("features", "encode", "refine_setup", "knn", "lookup", "line_check", "transition", "command")
IK_STAGES = ("targets", "solve", "check", "resolve", "error")
Spot = tuple  # (holder, attribute, stage) or (holder, attribute, stage, method): a call to time


class _Timed:
    """Stands in for an object whose method cannot be replaced (a C++ or cKDTree object): that one method timed."""

    def __init__(self, obj: object, method: str, timed: Callable):
        self._obj = obj
        setattr(self, method, timed)

    def __getattr__(self, name: str) -> object:
        return getattr(self._obj, name)


class StageClock:
    """Per-frame time [s] of named stages: `wrap(stage, fn)` adds fn's calls inside an open frame (`begin` … `end`)
    to that stage, less the time of wrapped calls made inside it (they count for their own stage)."""

    def __init__(self, clock: Callable[[], float] = time.perf_counter):
        self.clock = clock
        self.frames: list[dict[str, float]] = []  # stage → seconds, per frame
        self.whole: list[float] = []  # seconds per frame
        self._open: dict[str, float] | None = None
        self._t0 = 0.0
        self._inner: list[float] = []  # time of the wrapped calls inside each running wrapped call

    def begin(self) -> None:
        self._open, self._t0 = {}, self.clock()

    def end(self) -> None:
        self.whole.append(self.clock() - self._t0)
        self.frames.append(self._open)
        self._open = None

    def lap(self) -> None:
        """End the open frame and begin the next."""
        self.end()
        self.begin()

    def discard(self) -> None:
        """Drop the open frame."""
        self._open = None

    def add(self, stage: str, seconds: list[float]) -> None:
        """Add per-frame seconds measured elsewhere to the last len(seconds) frames, stage and whole."""
        start = len(self.frames) - len(seconds)
        for i, s in enumerate(seconds, start):
            self.frames[i][stage] = self.frames[i].get(stage, 0.0) + s
            self.whole[i] += s

    def wrap(self, stage: str, fn: Callable) -> Callable:
        def timed(*args, **kwargs):
            if self._open is None:
                return fn(*args, **kwargs)
            self._inner.append(0.0)
            t0 = self.clock()
            try:
                return fn(*args, **kwargs)
            finally:
                elapsed = self.clock() - t0
                inner = self._inner.pop()
                if self._open is not None:
                    self._open[stage] = self._open.get(stage, 0.0) + elapsed - inner
                if self._inner:
                    self._inner[-1] += elapsed
        return timed

    @contextlib.contextmanager
    def instrument(self, spots: list[Spot]) -> Iterator[None]:
        """Time the spots' calls while inside; every attribute is put back after."""
        saved = []
        for holder, attr, stage, *method in spots:
            current = getattr(holder, attr)
            saved.append((holder, attr, current, attr in vars(holder)))
            setattr(holder, attr, _Timed(current, method[0], self.wrap(stage, getattr(current, method[0])))
                    if method else self.wrap(stage, current))
        try:
            yield
        finally:
            for holder, attr, current, own in reversed(saved):
                if own:
                    setattr(holder, attr, current)
                else:
                    delattr(holder, attr)

    def summary(self, stages: tuple[str, ...]) -> dict:
        """p50, p99, max and mean of the whole [µs]; p50 and mean of each stage and of `other` [µs], and the share of
        the frames in which each stage ran."""
        whole = np.array(self.whole) * 1e6  # (F,)
        per = np.array([[f.get(s, 0.0) for s in stages] for f in self.frames]).reshape(len(whole), len(stages)) * 1e6
        other = whole - per.sum(axis=1)
        table = {s: per[:, i] for i, s in enumerate(stages)} | {"other": other}
        return {"frames": len(whole), "p50_us": float(np.percentile(whole, 50)),
                "p99_us": float(np.percentile(whole, 99)), "max_us": float(whole.max()), "mean_us": float(whole.mean()),
                "stages_p50_us": {s: float(np.percentile(v, 50)) for s, v in table.items()},
                "stages_mean_us": {s: float(v.mean()) for s, v in table.items()},
                "stages_share": {s: float(np.mean([s in f for f in self.frames])) for s in stages}}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    add_lookup_arguments(parser)
    parser.add_argument("--clips", nargs="*", default=None, help="clips (default: walk, punch, dance_b, jump)")
    parser.add_argument("--models", type=Path, default=None,
                        help="folder with the lwl2/ model folder (default: the shipped models/<robot>/)")
    parser.add_argument("--repeat", type=int, default=3, help="passes over the clips (default 3)")


def _ours_spots(stream) -> list[Spot]:
    """The streaming step's calls, by stage."""
    from lwl2_ros.core.retarget import frame_retarget

    frames = stream.frames
    spots: list[Spot] = [
        (frames, "_frames", "features", "prepare") if frames._frames is not None else
        (frame_retarget, "frame_features", "features"),
        (frames, "encode", "encode"), (stream.lookup.bank, "tree", "knn", "query"), (stream.lookup, "query", "lookup"),
        (stream.lines, "is_free", "line_check"), (stream, "set_target", "transition"), (stream, "tick", "command")]
    if frames.refiner is not None:
        spots.append((frames.refiner, "for_frame", "refine_setup"))
    return spots


def _ours_clip(stream, kp: np.ndarray, hips: np.ndarray | None, fps: float, clock: StageClock) -> list:
    """The streaming step on every frame of a clip (one frame, one command); the frames' results."""
    results = []
    target_frame = -1  # the frame of the current target
    with clock.instrument(_ours_spots(stream)):
        for t in range(len(kp)):
            clock.begin()
            frame = stream.on_frame(kp[t], None if hips is None else hips[t],
                                    None if target_frame < 0 else (t - target_frame) / fps)
            stream.tick()
            clock.end()
            target_frame = t if frame.accepted else target_frame
            results.append(frame)
    return results


def frame_targets(builder, kp: np.ndarray, hips: np.ndarray | None, t: int) -> np.ndarray:
    """(6, 3) IK targets of frame t: `TargetBuilder.frame_targets`, or the batch `targets` where it declines."""
    found = builder.frame_targets(kp[t], None if hips is None else hips[t])
    return found if found is not None else builder.targets(kp[t:t + 1], None if hips is None else hips[t:t + 1])[0]


def _ik_clip(ik, builder, kp: np.ndarray, hips: np.ndarray | None, fps: float, clock: StageClock) -> np.ndarray:
    """The IK retargeter's per-frame work on a clip (`retarget` with the velocity bound of `fps`, as `lwl2 evaluate`
    runs it, on the per-frame targets); the (T, 6, 3) targets."""
    targets = np.empty((len(kp), 6, 3))
    target_s = []
    for t in range(len(kp)):
        t0 = clock.clock()
        targets[t] = frame_targets(builder, kp, hips, t)
        target_s.append(clock.clock() - t0)
    spots = [(ik, "solve", "solve"), (ik, "_free", "check"), (ik, "_resolved", "resolve"), (ik, "error", "error")]
    done = len(clock.frames)
    with clock.instrument(spots):
        clock.begin()
        ik.retarget(targets, fps=fps, progress=lambda i, n: clock.lap())  # one lap per frame
    clock.discard()  # the return after the last frame
    if len(clock.frames) - done != len(kp):
        raise RuntimeError(f"IK timed {len(clock.frames) - done} of {len(kp)} frames")
    clock.add("targets", target_s)
    return targets


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.core.retarget.features import skeleton_hip_line
    from lwl2_ros.core.retarget.streaming import StreamingRetargeter
    from lwl2_ros.core.robot.ik import IkRetargeter
    from lwl2_ros.core.robot.targets import TargetBuilder
    from lwl2_ros.io.mocap import load_clip

    from .main import print_json
    from .methods import MethodRunner, Robot

    speed = SpeedRef()
    robot = Robot.load(args.robot)
    kin = robot.kin
    runner = MethodRunner(robot, "lwl2", args.models, **lookup_options(args))
    builder = TargetBuilder(kin)
    ours, ik_clock = StageClock(), StageClock()
    frames, target_diff = [], 0.0
    for _ in range(max(1, args.repeat)):
        for clip in args.clips or ("walk", "punch", "dance_b", "jump"):
            skel = load_clip(clip)
            kp, hips = skel.keypoint_positions(), skeleton_hip_line(skel)
            stream = StreamingRetargeter(robot.checker, runner.lookup, runner.art.encode_human, runner.graph,
                                         refiner=runner.refiner)
            frames += _ours_clip(stream, kp, hips, skel.fps, ours)
            targets = _ik_clip(IkRetargeter(kin, robot.caps, robot.exact), builder, kp, hips, skel.fps, ik_clock)
            target_diff = max(target_diff, float(np.abs(targets - builder.targets(kp, hips)).max()))
    speed.finish()
    impl = "native" if runner.lookup.native else "python"
    rows = [{"name": "ours", "impl": impl, **ours.summary(OURS_STAGES)},
            {"name": "ik", "impl": "python+pinocchio", **ik_clock.summary(IK_STAGES)}]
    result = _result(kin.spec.name, runner, rows, frames, target_diff, args.repeat) | speed.fields()
    _print(result, speed.line())
    if args.json:
        print_json(result)
    return 0


def _result(robot: str, runner, rows: list[dict], frames: list, target_diff: float, repeat: int) -> dict:
    ours, ik = rows
    ks = np.array([f.k for f in frames])
    return {"robot": robot, "frames": ours["frames"], "repeat": max(1, repeat), "rows": rows, "impls": IMPLS,
            "impl": ours["impl"], "ik_impl": ik["impl"],
            **{key: ours[key] for key in ("p50_us", "p99_us", "max_us", "mean_us")},
            "stages_p50_us": ours["stages_p50_us"],
            **{f"ik_{key}": ik[key] for key in ("p50_us", "p99_us", "max_us", "mean_us", "stages_p50_us")},
            "ik_targets_max_abs_diff_m": target_diff,
            "k_share": {str(k): float(np.mean(ks == k)) for k in sorted(set(runner.lookup.possible_k))},
            "graph_share": float(np.mean([f.mode == "graph" for f in frames])),
            "refined_share": float(np.mean([f.refined for f in frames])),
            "refine_iterations": runner.refiner.iterations, "bank": runner.bank.size,
            "latent_dim": runner.bank.latent_dim, "native": runner.lookup.native}


def _print(r: dict, speed_line: str) -> None:
    out = console()
    out.print(f"{r['robot']}: {r['frames']} frames ({r['repeat']} passes), p50 / p99 / max per frame; stages p50 "
              f"(each without the stages inside it; other: the rest of the frame)")
    for row in r["rows"]:
        share = row["stages_share"]
        stages = ", ".join(f"{s} {us:.0f}" + (f" (ran in {share[s]:.0%} of frames)" if share.get(s, 1.0) < 1 else "")
                           for s, us in row["stages_p50_us"].items())
        out.print(f"  {row['name']} ({row['impl']}): {row['p50_us']:.0f} / {row['p99_us']:.0f} / "
                  f"{row['max_us']:.0f} µs; {stages}", markup=False)
    out.print(f"ours / IK (p50): {r['p50_us'] / r['ik_p50_us']:.2f}; k used {r['k_share']}; refined "
              f"{r['refined_share']:.0%} ({r['refine_iterations']} steps); bank {r['bank']} poses, latent "
              f"{r['latent_dim']}-D", markup=False)
    out.print(speed_line)
