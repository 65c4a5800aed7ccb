"""`lwl2 bench retarget`: per-frame compute of the full streaming step (features, ONNX encode, k-NN,
largest feasible k, refinement, transition check and one checked command) on real clips, with the IK retargeter
on the same frames beside it. The step runs natively where the extension is built (`LWL2_NATIVE=0`: the Python
chain, for comparison)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from .common import add_lookup_arguments, add_robot_argument, console, lookup_options


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    add_lookup_arguments(parser)
    parser.add_argument("--clips", nargs="*", default=None, help="clips (default: walk, punch, dance_b, jump)")
    parser.add_argument("--models", type=Path, default=None,
                        help="folder with the lwl2/ model folder (default: the shipped models/<robot>/)")
    parser.add_argument("--repeat", type=int, default=3, help="passes over the clips (default 3)")


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.core.retarget.features import skeleton_hip_line
    from lwl2_ros.core.retarget.streaming import StreamingRetargeter
    from lwl2_ros.core.robot.ik import IkRetargeter
    from lwl2_ros.core.robot.targets import TargetBuilder
    from lwl2_ros.io.mocap import load_clip

    from .main import print_json
    from .methods import MethodRunner, Robot

    robot = Robot.load(args.robot)
    kin = robot.kin
    runner = MethodRunner(robot, "lwl2", args.models, **lookup_options(args))
    builder = TargetBuilder(kin)
    ik = IkRetargeter(kin, robot.caps, robot.exact)
    step_us, ik_us, ks, modes, refined = [], [], [], [], []
    for _ in range(max(1, args.repeat)):
        for clip in args.clips or ("walk", "punch", "dance_b", "jump"):
            skel = load_clip(clip)
            kp, hips = skel.keypoint_positions(), skeleton_hip_line(skel)
            stream = StreamingRetargeter(robot.checker, runner.lookup, runner.art.encode_human, runner.graph,
                                         refiner=runner.refiner)
            q_ik = kin.neutral()
            targets = builder.targets(kp, hips)
            target_frame = -1  # the frame of the current target
            for t in range(len(kp)):
                t0 = time.perf_counter()
                frame = stream.on_frame(kp[t], None if hips is None else hips[t],
                                        None if target_frame < 0 else (t - target_frame) / skel.fps)
                stream.tick()
                step_us.append((time.perf_counter() - t0) * 1e6)
                target_frame = t if frame.accepted else target_frame
                ks.append(frame.k)
                modes.append(frame.mode)
                refined.append(frame.refined)
                t0 = time.perf_counter()
                q_ik = ik.solve(targets[t], q_ik)
                ik_us.append((time.perf_counter() - t0) * 1e6)
    step = np.array(step_us)
    result = {"robot": kin.spec.name, "frames": len(step), "p50_us": float(np.percentile(step, 50)),
              "p99_us": float(np.percentile(step, 99)), "max_us": float(step.max()),
              "mean_us": float(step.mean()), "ik_p50_us": float(np.percentile(ik_us, 50)),
              "ik_p99_us": float(np.percentile(ik_us, 99)),
              "k_share": {str(k): float(np.mean(np.array(ks) == k)) for k in sorted(set(runner.lookup.possible_k))},
              "graph_share": float(np.mean(np.array(modes) == "graph")), "refined_share": float(np.mean(refined)),
              "refine_iterations": runner.refiner.iterations, "bank": runner.bank.size,
              "latent_dim": runner.bank.latent_dim, "native": runner.lookup.native}
    out = console()
    out.print(f"{kin.spec.name}: {len(step)} frames; streaming step p50 {result['p50_us']:.0f} µs, "
              f"p99 {result['p99_us']:.0f} µs, max {result['max_us']:.0f} µs; IK p50 {result['ik_p50_us']:.0f} µs "
              f"({result['ik_p50_us'] / result['p50_us']:.1f}× ours); k used {result['k_share']}; refined "
              f"{result['refined_share']:.0%} ({runner.refiner.iterations} steps); "
              f"bank {runner.bank.size} poses, latent {runner.bank.latent_dim}-D; "
              f"{'native step' if runner.lookup.native else 'Python step (LWL2_NATIVE=0 or not built)'}")
    if args.json:
        print_json(result)
    return 0
