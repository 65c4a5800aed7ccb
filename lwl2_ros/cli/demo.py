"""`lwl2 demo`: the main job on built-in defaults. A bundled DeepMimic clip is played through the node suite,
each node its own process (mocap_player → retargeter → transition_planner → collision_guard → pybullet_sim),
onto simulated Theo with the shipped LWL² model (`models/<robot>/lwl2`, or `--model DIR`). A recorder node
writes `/mocap/skeleton`, `/lwl2/target`, `/joint_commands` and `/joint_states` to a rosbag2; the report is
built from the recorded commands: every one scored again by capsules, exact geometry (coal and python-fcl),
PyBullet contacts, joint and velocity limits; tracking against the DESIGN §4 targets of the skeleton frame
last received before each command; plots and an animated GIF of the robot next to the human skeleton.

Without a trained model folder the retargeter uses its IK method (and the report says so). `--offline` runs
without ROS, in this process: IK targets streamed through the streaming retargeter's limiter and pose graph.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .common import add_robot_argument, console


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--clip", default="humanoid3d_punch",
                        help="mocap clip: DeepMimic name (punch, dance_b, ...), BVH file or skeleton bag")
    parser.add_argument("--out", type=Path, default=Path("lwl2_out/demo"), help="report folder")
    parser.add_argument("--loops", type=int, default=2, help="play the clip this many times (default 2)")
    parser.add_argument("--model", type=Path, default=None,
                        help="LWL² model folder (default models/<robot>/lwl2; IK when there is none)")
    parser.add_argument("--offline", action="store_true",
                        help="no ROS: IK targets through the transition planning and the limiter, in this process")
    parser.add_argument("--in-process", action="store_true", help="run the nodes in one `suite` process")
    parser.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: random)")
    parser.add_argument("--gif-fps", type=float, default=12.0, help="frame rate of the animated GIF")
    parser.add_argument("--no-gif", action="store_true", help="skip the animation (faster)")


@dataclass
class Scored:
    """A command stream and what it is scored against, ready for the report."""

    times: np.ndarray  # (F,) seconds from the first command
    commands: np.ndarray  # (F, n)
    keypoints: np.ndarray  # (F, 7, 3) human keypoints each command follows
    hip_lines: np.ndarray | None  # (F, 2, 3)
    targets: np.ndarray  # (F, 6, 3) DESIGN §4 targets each command is scored against
    held: int
    method: str
    pipeline: str  # how the commands were made, one line for the report
    extra_lines: list[str] = field(default_factory=list)
    extra_json: dict = field(default_factory=dict)
    state_times: np.ndarray | None = None  # (S,) /joint_states, seconds from the first command
    states: np.ndarray | None = None  # (S, n)
    velocities: np.ndarray | None = None  # (F, n) the commands' own velocity fields, when they carry them
    acceleration_limit: float | None = None  # [rad/s²] of the limiter that made the commands


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.core.errors import ConfigError

    if args.loops < 1:
        raise ConfigError(f"--loops must be >= 1, got {args.loops}")
    started = time.perf_counter()
    args.out.mkdir(parents=True, exist_ok=True)
    from lwl2_ros.core.collision.capsules import CapsuleModel
    from lwl2_ros.core.collision.exact_collision import CoalExactChecker
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.core.safety.feasibility import FeasibilityChecker
    from lwl2_ros.io.mocap import load_clip

    kin = RobotKinematics(args.robot)
    caps = CapsuleModel(kin)
    exact = CoalExactChecker(kin, caps.urdf)
    checker = FeasibilityChecker(kin, caps, exact)
    skel = load_clip(args.clip)
    out = console()
    out.print(f"clip {skel.source}: {skel.n_frames} frames at {skel.fps:.1f} fps × {args.loops}; "
              f"robot {kin.spec.name} ({kin.n} joints)")
    if args.offline:
        scored = _offline(args, kin, caps, exact, checker, skel)
    else:
        from .puppeteer import StopRequested, StopSignals

        stop = StopSignals()  # Ctrl-C and SIGTERM stop the node processes, also when the parent ignores SIGINT
        try:
            scored = _nodes(args, kin, skel, out)
        except (KeyboardInterrupt, StopRequested):
            out.print(f"interrupted ({stop.requested or 'SIGINT'}): the node processes were stopped; no report")
            return 130
        finally:
            stop.restore()
    return _report(args, kin, caps, exact, skel, scored, started, out)


# ------------------------------------------------------------------------------------------ offline
def _offline(args, kin, caps, exact, checker, skel) -> Scored:
    """IK targets per frame, streamed at the control rate as the transition planner does: each new target's
    straight line checked (else a path through the model folder's pose graph, when there is one), then the
    limiter (zero-order hold of the targets)."""
    from lwl2_ros.core.retarget.features import skeleton_hip_line
    from lwl2_ros.core.retarget.pose_graph import PoseGraph
    from lwl2_ros.core.retarget.streaming import StreamingRetargeter
    from lwl2_ros.core.robot.ik import IkRetargeter
    from lwl2_ros.core.robot.targets import TargetBuilder
    from lwl2_ros.io.bags import write_joint_state_bag

    keypoints = np.concatenate([skel.keypoint_positions()] * args.loops)  # (T, 7, 3)
    hips = skeleton_hip_line(skel)  # (T0, 2, 3) or None
    hip_line = None if hips is None else np.concatenate([hips] * args.loops)
    targets = TargetBuilder(kin).targets(keypoints, hip_line)  # (T, 6, 3)
    ik = IkRetargeter(kin, caps, exact).retarget(targets, fps=skel.fps)
    period = kin.spec.control_period_s
    duration = len(keypoints) / skel.fps
    ticks = np.arange(int(duration / period)) * period  # (F,)
    frame_of_tick = np.minimum((ticks * skel.fps).astype(int), len(keypoints) - 1)
    graph_path = (args.model or kin.spec.folder / "lwl2") / "pose_graph.npz"
    graph = PoseGraph.load(graph_path, checker) if graph_path.is_file() else None
    stream = StreamingRetargeter(checker, None, None, graph=graph, q0=kin.neutral(), period_s=period)  # type: ignore[arg-type]
    commands, velocities = np.empty((len(ticks), kin.n)), np.empty((len(ticks), kin.n))
    held = np.zeros(len(ticks), dtype=bool)
    last = -1
    for k, f in enumerate(frame_of_tick):
        if f != last:  # a new frame: plan the transition to its IK answer (all of them are feasible)
            last, clearance = f, checker.feasible_clearance(ik.q[f])
            if clearance is not None:
                stream.set_target(ik.q[f], clearance - caps.margin)
        cmd = stream.tick()
        commands[k], velocities[k], held[k] = cmd.q, cmd.v, cmd.held
    bag_dir = args.out / "joint_commands"
    _remove_own_bag(bag_dir)
    write_joint_state_bag(bag_dir, kin.joint_names, ticks, commands, velocities=velocities)
    return Scored(ticks, commands, keypoints[frame_of_tick],
                  None if hip_line is None else hip_line[frame_of_tick], targets[frame_of_tick], int(held.sum()),
                  "ik", f"offline: IK retargeter ({ik.seconds_per_frame * 1e6:.0f} µs/frame, "
                  f"{int(ik.resolved.sum())} frames resolved out of collision) → transitions ("
                  + (f"pose graph of {graph.n_nodes} nodes" if graph is not None else "straight lines only")
                  + f") → limiter at {1 / period:.0f} Hz, no ROS", extra_json={"bag": str(bag_dir.resolve())},
                  velocities=velocities, acceleration_limit=stream.limiter.amax)


def _remove_own_bag(path: Path) -> None:
    """Delete a bag folder left by an earlier run (only a rosbag2 folder)."""
    if (path / "metadata.yaml").is_file():
        import shutil

        shutil.rmtree(path)


# ------------------------------------------------------------------------------------------ node suite
def _nodes(args, kin, skel, out) -> Scored:
    """Run the node suite as processes with a recorder; score what was recorded."""
    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.core.safety.command_stream import DEFAULT_ACCELERATION

    from .processes import ProcessGroup
    from .puppeteer import SIM_CHAIN, chain_parameters, start_chain

    model = args.model if args.model is not None else kin.spec.folder / "lwl2"
    if args.model is not None and not (Path(args.model) / "manifest.json").is_file():
        raise ConfigError(f"--model {args.model}: not a model folder (no manifest.json)")
    method = "lwl2" if (Path(model) / "manifest.json").is_file() else "ik"
    if method == "ik":
        out.print(f"no trained model at {model}: the retargeter uses its IK method")
    bag_dir = args.out / "recording"
    _remove_own_bag(bag_dir)
    nodes = [*SIM_CHAIN, "recorder"]
    per_node = chain_parameters(nodes, args.robot, model=model if method == "lwl2" else None, method=method,
                                source=args.clip, loop=args.loops > 1, record=bag_dir,
                                extra={"mocap_player": {"max_loops": args.loops}})
    clip_s = skel.n_frames / skel.fps * args.loops
    with ProcessGroup(args.out / "logs", domain_id=args.domain_id) as group:
        t0 = time.monotonic()
        names = start_chain(group, nodes, per_node, args.robot, in_process=args.in_process)
        out.print(f"started {', '.join(names)} (ROS_DOMAIN_ID={group.domain_id}) in {time.monotonic() - t0:.1f} s; "
                  f"playing {clip_s:.1f} s of mocap")
        player = "suite" if args.in_process else "mocap_player"
        if not group.wait_for_log(player, r"\[mocap_player\]: finished", 60.0 + 3 * clip_s):
            group.check_alive()
            raise ConfigError(f"the mocap player did not finish within {60 + 3 * clip_s:.0f} s "
                              f"(logs in {group.log_dir})")
        time.sleep(1.0)  # the last commands and states
        group.check_alive()
        group.stop_all()
    scored = _from_recording(bag_dir, kin, method, names, args)
    scored.acceleration_limit = float(per_node.get("transition_planner", {}).get(
        "acceleration", _configured("transition_planner", "acceleration", args.robot, DEFAULT_ACCELERATION)))
    return scored


def _configured(node: str, name: str, robot: str, default: float) -> float:
    """A node parameter of `config/<robot>.yaml`, or `default` when the file or the value is absent."""
    import yaml

    from .processes import robot_params_file

    path = robot_params_file(robot)
    if path is None:
        return default
    doc = yaml.safe_load(path.read_text()) or {}
    return float(((doc.get(node) or {}).get("ros__parameters") or {}).get(name, default))


def command_accelerations(commands: np.ndarray, velocities: np.ndarray, period: float) -> np.ndarray:
    """(F,) the largest joint acceleration [rad/s²] of each command: the change of its velocity field over the
    time the limiter planned it for (|step| / |velocity|, at most one period; one period for a command at rest).
    commands, velocities: (F, n)."""
    if len(commands) < 2:
        return np.zeros(len(commands))
    step = np.abs(np.diff(commands, axis=0)).max(axis=1)  # (F - 1,)
    speed = np.abs(velocities[1:]).max(axis=1)
    dt = np.where(speed > 1e-9, step / np.maximum(speed, 1e-12), period)
    dt = np.clip(dt, 1e-6, period)
    return np.r_[0.0, np.abs(np.diff(velocities, axis=0)).max(axis=1) / dt]


def stops_at_once(commands: np.ndarray, velocities: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(F,) True where a command stops at once by design: a hold (every velocity zero) or the joint whose velocity
    changes most stopping at a joint limit. commands, velocities: (F, n); lower, upper: (n,)."""
    held = ~np.abs(velocities).any(axis=1)
    change = np.abs(np.diff(velocities, axis=0, prepend=velocities[:1]))  # (F, n)
    joint = change.argmax(axis=1)  # (F,)
    q = commands[np.arange(len(commands)), joint]
    at_limit = (q <= lower[joint] + 1e-9) | (q >= upper[joint] - 1e-9)
    return held | at_limit


def _from_recording(bag_dir: Path, kin, method: str, names: list[str], args) -> Scored:
    """Commands, states and skeleton frames of the recording, each command paired with the last frame."""
    from lwl2_ros.core.errors import ConfigError
    from lwl2_ros.core.retarget.features import skeleton_hip_line
    from lwl2_ros.core.robot.targets import TargetBuilder
    from lwl2_ros.io.bags import iter_raw, read_joint_state_bag, read_skeleton_bag

    def receive_times(topic: str) -> np.ndarray:
        return np.array([t for _, t, _, _ in iter_raw(bag_dir, [topic])], dtype=np.int64)

    cmd_ns = receive_times("/joint_commands")
    if cmd_ns.size == 0:
        raise ConfigError(f"{bag_dir}: no /joint_commands were recorded (logs in {args.out / 'logs'})")
    cmd_names, _, commands, velocities = read_joint_state_bag(bag_dir, "/joint_commands")
    order = [cmd_names.index(n) for n in kin.joint_names]
    commands = commands[:, order]  # (F, n)
    velocities = None if velocities is None else velocities[:, order]
    skel = read_skeleton_bag(bag_dir, topic="/mocap/skeleton")
    skel_ns = receive_times("/mocap/skeleton")
    # the stream from the first skeleton frame on (before it the planner holds the start pose)
    keep = cmd_ns >= skel_ns[0]
    pre_roll = int(np.sum(~keep))
    if not keep.any():
        raise ConfigError(f"{bag_dir}: no /joint_commands after the first skeleton frame (logs in {args.out / 'logs'})")
    cmd_ns, commands = cmd_ns[keep], commands[keep]
    velocities = None if velocities is None else velocities[keep]
    kp_all = skel.keypoint_positions()  # (T, 7, 3)
    hips_all = skeleton_hip_line(skel)  # (T, 2, 3) or None
    # each command follows the frame received last before it (commands before the first frame: frame 0)
    frame = np.clip(np.searchsorted(skel_ns, cmd_ns, side="right") - 1, 0, len(skel_ns) - 1)  # (F,)
    targets = TargetBuilder(kin).targets(kp_all, hips_all)[frame]  # (F, 6, 3)
    t0 = cmd_ns[0]
    st_ns = receive_times("/joint_states")
    states = None
    if st_ns.size:
        st_names, _, st_pos, _ = read_joint_state_bag(bag_dir, "/joint_states")
        states = st_pos[:, [st_names.index(n) for n in kin.joint_names]]
    repeats = int(np.sum(np.all(np.abs(np.diff(commands, axis=0)) < 1e-12, axis=1)))
    lines = [f"- recording: `{bag_dir.name}/` (rosbag2: {len(skel_ns)} skeleton frames, {len(keep)} commands, "
             f"{len(st_ns)} joint states); scored: the {len(cmd_ns)} commands from the first skeleton frame on "
             f"({pre_roll} before it, at the start pose, left out)"]
    return Scored((cmd_ns - t0) / 1e9, commands, kp_all[frame], None if hips_all is None else hips_all[frame], targets,
                  repeats, method, f"node processes: {', '.join(names)}"
                  + (" (all nodes in one process)" if args.in_process else ""), lines,
                  {"bag": str(bag_dir.resolve()), "skeleton_frames": int(len(skel_ns)), "states": int(len(st_ns)),
                   "pre_roll_commands": pre_roll},
                  (st_ns - t0) / 1e9 if states is not None else None, states, velocities)


# ------------------------------------------------------------------------------------------ report
def _report(args, kin, caps, exact, skel, s: Scored, started: float, out) -> int:
    from lwl2_ros.core.collision.exact_collision import FclExactChecker
    from lwl2_ros.sim.pybullet_robot import PyBulletRobot
    from lwl2_ros.sim.render import plot_timeseries, render_animation, render_strip

    from .main import print_json

    commands, period = s.commands, kin.spec.control_period_s
    second = FclExactChecker(kin, exact)
    clearance = caps.min_distance_many(commands)  # (F,)
    capsule_hits = clearance < caps.margin
    coal_hits = np.array([exact.in_collision(q) for q in commands])
    fcl_hits = np.array([second.in_collision(q) for q in commands])
    limit_hits = np.array([not kin.within_limits(q) for q in commands])
    # velocity over the real spacing of the commands (at least one control period: the planner emits at once
    # on a new target, and a recording may group messages), and the commands' own velocity fields
    step = np.abs(np.diff(commands, axis=0, prepend=commands[:1]))  # (F, n)
    dt = np.maximum(np.diff(s.times, prepend=s.times[0]), period)  # (F,)
    speed_ratio = np.max(step / (kin.velocity_limit * dt[:, None]), axis=1)  # (F,) 1 = at the limit
    if s.velocities is not None:
        speed_ratio = np.maximum(speed_ratio, np.max(np.abs(s.velocities) / kin.velocity_limit, axis=1))
    speed_hits = speed_ratio > 1 + 1e-6
    accel = None if s.velocities is None else command_accelerations(commands, s.velocities, period)  # (F,)
    over = None if accel is None or s.acceleration_limit is None else accel > s.acceleration_limit * (1 + 1e-6)
    with PyBulletRobot(kin.spec) as sim:
        contacts = []
        for q in commands:
            sim.set_pose(q)
            contacts.append(bool(sim.self_contacts(exact.link_pairs)))
    pybullet_hits = np.array(contacts)
    collision = capsule_hits | coal_hits | fcl_hits | pybullet_hits
    joi = kin.joi_positions_many(commands)  # (F, 6, 3)
    track = np.linalg.norm(joi - s.targets, axis=2).mean(axis=1)  # (F,)

    csv = args.out / "joint_commands.csv"
    np.savetxt(csv, np.column_stack([s.times, commands]), delimiter=",", fmt="%.6f",
               header="t," + ",".join(kin.joint_names), comments="")
    series = {"tracking error": track * 1e3, "minimum capsule clearance": clearance * 1e3}
    labels = {"tracking error": "error [mm]", "minimum capsule clearance": "clearance [mm]"}
    state_lag = None
    if s.states is not None and len(s.states):
        # how far the simulated robot is from the command it was last sent (per command, largest joint)
        idx = np.clip(np.searchsorted(s.state_times, s.times, side="right") - 1, 0, len(s.states) - 1)
        state_lag = np.max(np.abs(s.states[idx] - commands), axis=1)  # (F,)
        series["simulated robot vs command"] = np.degrees(state_lag)
        labels["simulated robot vs command"] = "largest joint gap [deg]"
    plots = plot_timeseries(args.out / "tracking_and_clearance.png", s.times, series, labels,
                            f"{kin.spec.name}: {skel.source.split('/')[-1]} ({s.method})")
    gif = None
    if not args.no_gif:
        picks = _even_picks(s.times, 1.0 / args.gif_fps)
        gif = render_animation(args.out / "robot_and_human.gif", caps, commands[picks], s.keypoints[picks],
                               fps=args.gif_fps, hip_lines=None if s.hip_lines is None else s.hip_lines[picks],
                               title=f"{kin.spec.name} following {Path(skel.source).stem}")
    strip_picks = np.linspace(0, len(commands) - 1, 4).astype(int)
    strip = render_strip(args.out / "robot_and_human.png", caps, commands[strip_picks], s.keypoints[strip_picks],
                         [f"t = {s.times[i]:.2f} s" for i in strip_picks],
                         hip_lines=None if s.hip_lines is None else s.hip_lines[strip_picks])
    report = args.out / "report.md"
    rows = [("capsules", capsule_hits), ("exact geometry (coal)", coal_hits), ("exact geometry (python-fcl)", fcl_hits),
            ("PyBullet self-contacts", pybullet_hits), ("joint limits", limit_hits), ("velocity limits", speed_hits)]
    rate = (len(commands) - 1) / s.times[-1] if len(commands) > 1 and s.times[-1] > 0 else 0.0
    method_text = {"lwl2": "LWL² (encoder, k-NN over the pose bank, largest feasible k, refined towards the "
                           "joint-of-interest targets when feasible)",
                   "ik": "IK retargeter (no trained model)"}[s.method]
    lines = [f"# lwl2 demo: {kin.spec.name} following `{Path(skel.source).name}`", "",
             f"- clip: {skel.source} ({skel.n_frames} frames at {skel.fps:.1f} fps, played {args.loops}×, "
             f"license: {skel.license})",
             f"- retargeting: {method_text}",
             f"- pipeline: {s.pipeline}",
             f"- command stream: {len(commands)} commands over {s.times[-1]:.2f} s ({rate:.0f} Hz on average), "
             f"{s.held} held or repeated",
             f"- tracking error (mean over commands, 6 joints of interest): **{track.mean() * 1e3:.1f} mm**",
             f"- minimum capsule clearance: **{clearance.min() * 1e3:.1f} mm**",
             f"- commands flagged by any check: **{int(collision.sum())}**",
             *_acceleration_lines(accel, s.acceleration_limit),
             *s.extra_lines, "",
             "| check | flagged commands |", "|---|---|"]
    lines += [f"| {name} | {int(hits.sum())} |" for name, hits in rows]
    if state_lag is not None:
        lines += ["", "The simulated robot (PyBullet position motors) stayed within "
                  f"{np.degrees(state_lag.max()):.1f}° of the commands "
                  f"(median {np.degrees(np.median(state_lag)):.2f}°)."]
    lines += ["", f"![tracking and clearance]({plots.name})", "", f"![robot and human]({strip.name})", ""]
    if gif is not None:
        lines += [f"![robot and human]({gif.name})", ""]
    lines += [f"Recorded commands: `{Path(s.extra_json['bag']).name}/` (rosbag2, sensor_msgs/JointState on "
              f"/joint_commands) and `{csv.name}`.", ""]
    report.write_text("\n".join(lines))
    out.print("\n".join(lines[2:10]))
    out.print(f"report: {report}  ({time.perf_counter() - started:.1f} s)")
    if args.json:
        print_json({"frames": len(commands), "collision_frames": int(collision.sum()),
                    "tracking_mm": float(track.mean() * 1e3), "report": str(report.resolve()),
                    "limit_violations": int(limit_hits.sum() + speed_hits.sum()),
                    "joint_limit_violations": int(limit_hits.sum()), "velocity_violations": int(speed_hits.sum()),
                    "max_speed_ratio": float(speed_ratio.max()),
                    "min_clearance_mm": float(clearance.min() * 1e3), "held": s.held, "method": s.method,
                    "max_acceleration": None if accel is None else float(accel.max()),
                    "acceleration_over_limit": None if over is None else int(over.sum()),
                    "acceleration_over_limit_moving": None if over is None else
                    int(np.sum(over & ~stops_at_once(commands, s.velocities, kin.lower, kin.upper))),
                    "robot": kin.spec.name, "clip": skel.source, "offline": bool(args.offline),
                    "state_lag_deg": None if state_lag is None else float(np.degrees(state_lag.max())),
                    **s.extra_json})
    return 0


def _acceleration_lines(accel: np.ndarray | None, limit: float | None) -> list[str]:
    """The report's line on the commands' accelerations (none without velocity fields)."""
    if accel is None:
        return []
    text = (f"- acceleration (velocity change per command): p99 {np.percentile(accel, 99):.0f}, "
            f"max {accel.max():.0f} rad/s²")
    if limit is not None:
        over = int(np.sum(accel > limit * (1 + 1e-6)))
        text += (f"; {over} commands above the limiter's {limit:g} rad/s² (a hold, an e-stop or a joint limit "
                 "stops at once, whatever the acceleration)")
    return [text]


def _even_picks(times: np.ndarray, step_s: float) -> np.ndarray:
    """Indices of the commands closest to every `step_s` seconds."""
    want = np.arange(times[0], times[-1] + 1e-9, step_s)
    idx = np.clip(np.searchsorted(times, want), 0, len(times) - 1)
    return np.unique(idx)
