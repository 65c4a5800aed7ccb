"""`lwl2 bench pipeline`: skeleton publish → first `/joint_commands` carrying that stamp, through the real node
processes, next to a bare relay chain of as many processes and hops, and the in-process composition.

A probe process (`lwl2_ros.nodes.bench_probe`) publishes PoseArray skeletons of a clip at `--rate` with unique
stamps and is also the ideal driver on `/joint_states`. Three phases run one after the other, each in a fresh
process group on the same ROS domain (loopback Fast DDS profile):

1. `nodes`: retargeter → transition_planner → collision_guard, one process each (4 hops with the probe);
2. `relay`: three bare relay processes (`lwl2_ros.nodes.relay`), the same 4 hops;
3. `inprocess`: the same three nodes in one `suite` process.

With `--hops` the probe also time-stamps the first arrival on `/lwl2/target` and `/lwl2/planned` (where
the time goes, per stage; the extra subscriptions cost the publishers a little). With `--cpu-hog` a busy loop
pinned to one CPU runs through all the phases (`cpu_hog.py`; reported as `cpu_hog` in the JSON).

The probe only records (the stamps it sent, the first arrival of each stamp, how late it sent); the matching and
the percentiles are made here (`probe_summary`). Every phase names the code that ran (`impl`).

With `--source natnet` the `nodes` phase gets the live-mocap front end instead of the probe's skeletons: the NatNet
simulator (`sim/natnet_server.py`, in this process, unicast on a random loopback port) streams the clip at `--rate`
to a `natnet_bridge` process, whose `/mocap/skeleton` (stamped with the capture time) feeds the chain. The probe is
then only the ideal driver and the sink (its own skeletons go to an unused topic); every frame the simulator
captured during the measurement is matched to the bridge's stamp of it (the capture time plus the least loopback
delay, within 2 ms) and to the first `/joint_commands` carrying that stamp: `lost` counts the frames that never
came out, `natnet_lost` those that never left the bridge; `skeleton_error_mm` is the largest keypoint error of the
streamed (float32) bone poses through the bridge's conversion, over every frame of the clip at that rate.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

from .common import add_robot_argument, console
from .speed_ref import SpeedRef

CHAIN = ("retargeter", "transition_planner", "collision_guard")
PHASES = ("nodes", "relay", "inprocess")
NATNET_PHASES = ("nodes", "relay")
NATNET_MATCH_NS = 2_000_000  # a bridge stamp is a capture's when within this of it (the least loopback delay)
NATNET_UNUSED = "/bench/natnet_unused"  # where the probe's own skeletons go when the simulator is the source
DEFAULT_LOG_DIR = Path("lwl2_out") / "bench_pipeline" / "logs"
RAW_KEYS = ("sent_ns", "reply_arrivals", "tap_arrivals", "send_late_ms")  # the probe's record, summarised here


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--rate", type=float, default=240.0, help="skeleton rate [Hz] (default 240)")
    parser.add_argument("--seconds", type=float, default=10.0, help="measurement length per phase [s] (default 10)")
    parser.add_argument("--model", type=Path, default=None, help="LWL² model folder (default models/<robot>/lwl2)")
    parser.add_argument("--method", choices=("lwl2", "ik"), default="lwl2", help="retargeting method (default lwl2)")
    parser.add_argument("--clip", default="humanoid3d_punch", help="clip of the skeletons (default humanoid3d_punch)")
    parser.add_argument("--phases", default=None,
                        help=f"comma-separated phases to run (default {','.join(PHASES)}; with --source natnet "
                             f"{','.join(NATNET_PHASES)})")
    parser.add_argument("--source", choices=("probe", "natnet"), default="probe",
                        help="skeletons of the nodes phase: the probe's (default), or the NatNet simulator through "
                             "natnet_bridge (capture stamp → /joint_commands)")
    parser.add_argument("--hops", action="store_true", help="also time the intermediate topics")
    parser.add_argument("--raw-relay", action="store_true", help="relays forward CDR bytes (no deserialisation)")
    parser.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: random)")
    parser.add_argument("--log-dir", type=Path, default=DEFAULT_LOG_DIR,
                        help=f"folder for the process logs (default {DEFAULT_LOG_DIR})")
    parser.add_argument("--warmup-timeout", type=float, default=90.0,
                        help="give up on a phase when nothing came back after this long [s] (default 90)")
    parser.add_argument("--latencies", action="store_true", help="include every latency [ms] in the JSON")
    parser.add_argument("--executor", choices=("events", "single", "multi"), default=None,
                        help="executor of every process in every phase (default: $LWL2_EXECUTOR, else events)")
    parser.add_argument("--cpu-hog", action="store_true",
                        help="run a busy-loop process pinned to one CPU during every phase (the nodes and the relay "
                             "chain under the same load)")


def percentiles(values_ms: Sequence[float]) -> dict[str, float | None]:
    """p50, p90, p99, max and mean of latencies [ms] (numpy's linear percentiles; None when there are none)."""
    import numpy as np

    if not len(values_ms):
        return {"p50_ms": None, "p90_ms": None, "p99_ms": None, "max_ms": None, "mean_ms": None}
    a = np.asarray(values_ms, dtype=float)
    p50, p90, p99 = np.percentile(a, [50, 90, 99])
    return {"p50_ms": float(p50), "p90_ms": float(p90), "p99_ms": float(p99), "max_ms": float(a.max()),
            "mean_ms": float(a.mean())}


def match_stamps(sent_ns: Sequence[int], arrivals: Iterable[Sequence[int]]) -> dict:
    """The stamps sent [ns], each matched with the first arrival that carries it. `arrivals`: (stamp, receive time)
    [ns] pairs in the order received; a stamp's later copies are ignored, stamps may come back in any order, and
    stamps never sent (the warm-up's) are ignored. Returns sent, received, lost, the latencies' `percentiles` [ms]
    and the latencies in send order (`latencies_ms`)."""
    first: dict[int, int] = {}
    for stamp, t_ns in arrivals:
        first.setdefault(int(stamp), int(t_ns))
    latencies = [(first[s] - s) / 1e6 for s in sent_ns if s in first]
    return {"sent": len(sent_ns), "received": len(latencies), "lost": len(sent_ns) - len(latencies),
            **percentiles(latencies), "latencies_ms": latencies}


def probe_summary(raw: dict) -> dict:
    """A phase's figures from the probe's record (its result file): the reply stamps matched (`match_stamps`), each
    tapped topic's first arrivals (`hops`: received and percentiles), the p99 of how late the probe sent
    (`send_late_p99_ms`), the probe's other fields as they are. A record without stamps (an error) is returned as is."""
    if "sent_ns" not in raw:
        return dict(raw)
    sent = raw["sent_ns"]
    out = {k: v for k, v in raw.items() if k not in RAW_KEYS}
    out.update(match_stamps(sent, raw["reply_arrivals"]))
    out["latencies_ms"] = [round(x, 4) for x in out["latencies_ms"]]
    hop_keys = ("sent", "lost", "latencies_ms")
    out["hops"] = {topic: {k: v for k, v in match_stamps(sent, got).items() if k not in hop_keys}
                   for topic, got in raw.get("tap_arrivals", {}).items()}
    out["send_late_p99_ms"] = percentiles(raw["send_late_ms"])["p99_ms"]
    return out


def phase_impl(phase: str, args: argparse.Namespace, verdicts: str) -> str:
    """What ran in a phase: its processes, their executor, the verdict path and method of the nodes."""
    if phase == "relay":
        how = "forwarding CDR bytes" if args.raw_relay else "deserialise + publish"
        return f"{len(CHAIN)} relay processes (rclpy, {how}), {args.executor} executor"
    where = "one process each" if phase == "nodes" else "one suite process"
    front = ("NatNet simulator (in the bench process, unicast loopback, natnet 4.1) → natnet_bridge (natnet client "
             "library, rclpy) → " if phase == "nodes" and getattr(args, "source", "probe") == "natnet" else "")
    return (f"{front}{', '.join(CHAIN)} ({where}, rclpy), {args.executor} executor, {verdicts} verdicts, "
            f"method {args.method}")


def _probe_params(args: argparse.Namespace, result: Path, output: str, input_: str, input_type: str,
                  driver: bool, taps: list[str]) -> dict:
    params = {"rate": float(args.rate), "seconds": float(args.seconds), "clip": args.clip, "output": output,
              "input": input_, "input_type": input_type, "result_file": str(result),
              "warmup_timeout_s": float(args.warmup_timeout), "settle_s": min(1.0, args.seconds / 4),
              "drain_s": min(1.0, max(0.3, args.seconds / 4)),
              "robot": args.robot if driver else ""}
    if taps:
        params["taps"] = taps
    return params


def _run_phase(phase: str, args: argparse.Namespace, log_root: Path, domain_id: int) -> dict:
    """Start one phase's processes and the probe, wait for the probe's result, stop everything."""
    from lwl2_ros.nodes.qos_depths import PIPELINE_DEPTH, PLANNED_DEPTH, STREAM_DEPTH

    from .processes import ProcessGroup, write_params_file
    from .puppeteer import chain_parameters, node_params_files

    log_dir = log_root / phase
    result = log_dir / "probe_result.json"
    started = time.monotonic()
    natnet = phase == "nodes" and args.source == "natnet"
    server = _start_natnet_server(args) if natnet else None
    with ProcessGroup(log_dir, domain_id=domain_id) as group:
        group.env["LWL2_EXECUTOR"] = args.executor  # the same executor for the nodes, the relays and the probe
        if phase == "relay":
            hops = [f"/bench/hop{i}" for i in range(len(CHAIN) + 1)]
            msgtype = "geometry_msgs/msg/PoseArray"
            # each hop keeps as many messages as the nodes' hop does: skeletons and targets PIPELINE_DEPTH,
            # planned commands PLANNED_DEPTH, the guard's commands STREAM_DEPTH
            depth = [PIPELINE_DEPTH, PIPELINE_DEPTH, PLANNED_DEPTH, STREAM_DEPTH]
            for i in range(len(CHAIN)):
                group.start_node("relay", {"input": hops[i], "output": hops[i + 1], "type": msgtype,
                                           "raw": bool(args.raw_relay), "input_depth": depth[i],
                                           "output_depth": depth[i + 1]}, name=f"relay{i}", node_name=f"relay{i}")
            probe = _probe_params(args, result, hops[0], hops[-1], msgtype, False,
                                  hops[1:-1] if args.hops else [])
            if args.hops:
                probe["taps_type"] = msgtype
        else:
            per_node = chain_parameters(list(CHAIN), args.robot, model=args.model, method=args.method)
            overrides = write_params_file(log_dir / "params.yaml", per_node)
            files = node_params_files(args.robot, overrides)
            if phase == "nodes":
                for node in CHAIN:
                    group.start_node(node, params_file=files)
            else:
                group.start_node("suite", params_file=files, args=["--nodes", ",".join(CHAIN)])
            if server is not None:
                port = server.config.command_port
                group.start_node("natnet_bridge", {"connection_type": "unicast", "command_port": port,
                                                   "data_port": port, "nominal_rate": float(args.rate)})
                probe = _probe_params(args, result, NATNET_UNUSED, "/joint_commands", "sensor_msgs/msg/JointState",
                                      True, ["/mocap/skeleton"])
                probe["taps_type"] = "geometry_msgs/msg/PoseArray"
            else:
                probe = _probe_params(args, result, "/mocap/skeleton", "/joint_commands",
                                      "sensor_msgs/msg/JointState", True,
                                      ["/lwl2/target", "/lwl2/planned"] if args.hops else [])
        group.start_node("bench_probe", probe)
        limit = args.warmup_timeout + args.seconds + 30.0
        deadline = time.monotonic() + limit
        while time.monotonic() < deadline and group.alive("bench_probe"):
            dead = [c for c in group.dead() if c.name != "bench_probe"]
            if dead:
                break
            time.sleep(0.1)
        dead = [c for c in group.dead() if c.name != "bench_probe"]
        if group.alive("bench_probe"):
            group.stop("bench_probe")
    if server is not None:
        server.stop()
    out: dict = {"phase": phase, "wall_s": time.monotonic() - started, "log_dir": str(log_dir)}
    try:
        raw = json.loads(result.read_text())
        out.update(natnet_summary(raw, server) if server is not None else probe_summary(raw))
    except (OSError, ValueError):
        out["error"] = f"the probe wrote no result (log {log_dir / 'bench_probe.log'})"
    if dead:
        out["error"] = "; ".join(f"{c.name} exited with code {c.returncode} (log {c.log_path})" for c in dead)
    if "error" in out or not out.get("received"):
        tails = {c.name: c.tail(8) for c in group.children.values()}
        out["log_tails"] = tails
    return out


def _start_natnet_server(args: argparse.Namespace):
    """The NatNet simulator streaming `args.clip` at `args.rate` (looping) on a free loopback port, started."""
    import socket

    from lwl2_ros.io.mocap import load_clip
    from lwl2_ros.sim.natnet_server import MotiveRig, NatNetServer, ServerConfig

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = int(s.getsockname()[1])
    rig = MotiveRig.from_clip(load_clip(args.clip))
    return NatNetServer(rig, ServerConfig(rate=float(args.rate), command_port=port, data_port=port, loop=True)).start()


def skeleton_error_mm(clip: str, rate: float) -> float:
    """Largest keypoint error [mm] of the simulator's bone poses sent as float32 and converted as the bridge does,
    over every frame of `clip` streamed at `rate`."""
    import numpy as np

    from lwl2_ros.io.mocap import load_clip
    from lwl2_ros.io.motive_skeleton import BoneMap, BoneTree, keypoint_positions
    from lwl2_ros.nodes.natnet_bridge import default_bone_map
    from lwl2_ros.sim.natnet_server import MotiveRig, clip_points

    skel = load_clip(clip)
    rig = MotiveRig.from_clip(skel)
    tree = BoneTree(rig.bones, "Skeleton1")
    names, _ = clip_points(skel)
    rows = BoneMap.load(default_bone_map()).resolve(tree, names)
    kp_bones = [rig.keypoints[k] for k in names]
    kp_rows = [tree.names.index(b) for b in kp_bones]
    worst = 0.0
    n = int(np.ceil(skel.n_frames / skel.fps * rate))
    for i in range(n):
        world = rig.world_at(i / rate, loop=True)  # (B, 3), y up
        pos, quat = rig.local_poses(world)
        got = keypoint_positions(tree, rows, pos.astype(np.float32), quat.astype(np.float32))  # (K, 3), z up
        want = keypoint_positions(tree, np.array(kp_rows), world, np.tile([0.0, 0, 0, 1], (len(world), 1)),
                                  local=False)
        worst = max(worst, float(np.abs(got - want).max()))
    return worst * 1e3


def natnet_summary(raw: dict, server) -> dict:
    """The nodes phase's figures with the simulator as the source: every frame it captured while the probe measured,
    matched to the bridge's stamp (`/mocap/skeleton`, first arrival) and the first `/joint_commands` with it."""
    import bisect

    if "sent_ns" not in raw or not raw["sent_ns"]:
        return dict(raw)
    w0, w1 = min(raw["sent_ns"]), max(raw["sent_ns"])
    captures = sorted(c for c, _ in server.captures.values() if w0 <= c <= w1)
    bridged = sorted(int(s) for s, _ in raw.get("tap_arrivals", {}).get("/mocap/skeleton", []))
    commands: dict[int, int] = {}
    for stamp, t_ns in raw["reply_arrivals"]:
        commands.setdefault(int(stamp), int(t_ns))
    latencies, natnet_lost = [], 0
    for c in captures:
        k = bisect.bisect_left(bridged, c - NATNET_MATCH_NS // 4)
        stamp = bridged[k] if k < len(bridged) and abs(bridged[k] - c) <= NATNET_MATCH_NS else None
        if stamp is None:
            natnet_lost += 1
        elif stamp in commands:
            latencies.append((commands[stamp] - stamp) / 1e6)
    out = {k: v for k, v in raw.items() if k not in RAW_KEYS}
    out.update({"sent": len(captures), "received": len(latencies), "lost": len(captures) - len(latencies),
                "natnet_lost": natnet_lost, **percentiles(latencies), "latencies_ms": [round(x, 4) for x in latencies],
                "send_late_p99_ms": percentiles(raw.get("send_late_ms", []))["p99_ms"], "hops": {},
                "natnet_frames": server.frames, "natnet_sent": server.sent, "natnet_skipped": server.skipped})
    return out


def _ratio(a: float | None, b: float | None) -> float | None:
    return a / b if a is not None and b else None


def verdict(payload: dict) -> tuple[bool, bool, str]:
    """(baseline_ok, target_met, why) of a bench payload. The baseline counts only when the bare relay
    chain lost nothing and the probe kept its schedule in that phase (p99 lateness at most half a period):
    otherwise the machine stalled while the baseline was measured and the ratios say nothing. The target:
    nothing lost, p50 within 1.5× and p99 within 2× of the relay chain."""
    half_period_ms = 500.0 / payload["rate_hz"]
    late = (payload.get("send_late_p99_ms") or {}).get("relay")
    if payload.get("relay_lost") is None or payload.get("p50_ratio") is None:
        return False, False, "no relay phase"
    if payload["relay_lost"] > 0 or late is None or late > half_period_ms:
        return False, False, (f"baseline disturbed (the relay chain lost {payload['relay_lost']}, the probe sent "
                              f"{late if late is not None else float('nan'):.1f} ms late at p99): no verdict")
    met = payload["lost"] == 0 and payload["p50_ratio"] <= 1.5 and payload["p99_ratio"] <= 2.0
    return True, met, "target met" if met else "target missed"


def run(args: argparse.Namespace) -> int:
    from contextlib import nullcontext

    from lwl2_ros.core import native
    from lwl2_ros.core.errors import ConfigError

    from .cpu_hog import CpuHog
    from .processes import random_domain_id

    if not args.rate > 0 or not args.seconds > 0:
        raise ConfigError(f"--rate and --seconds must be > 0, got {args.rate} and {args.seconds}")
    default_phases = NATNET_PHASES if args.source == "natnet" else PHASES
    phases = [p.strip() for p in (args.phases or ",".join(default_phases)).split(",") if p.strip()]
    bad = [p for p in phases if p not in PHASES]
    if bad or not phases:
        raise ConfigError(f"--phases: unknown {bad or 'empty'}; choose from {list(PHASES)}")
    out = console()
    args.executor = args.executor or os.environ.get("LWL2_EXECUTOR", "events").strip().lower() or "events"
    log_root = Path(args.log_dir)
    log_root.mkdir(parents=True, exist_ok=True)
    domain_id = args.domain_id if args.domain_id is not None else random_domain_id()
    results: dict[str, dict] = {}
    speed = SpeedRef()
    verdicts = "native" if native.available() else "python"
    load_before = os.getloadavg()[0]
    hog = CpuHog() if args.cpu_hog else None
    with hog if hog is not None else nullcontext():
        if hog is not None:
            out.print(f"cpu hog: a busy loop on CPU {hog.cpu} through every phase")
        _run_phases(phases, args, log_root, domain_id, results, out, verdicts)
    speed.finish()
    _report(args, results, out, domain_id, log_root, load_before, hog, speed)
    return 0 if not any("error" in r for r in results.values()) else 1


def _run_phases(phases: list[str], args: argparse.Namespace, log_root: Path, domain_id: int, results: dict,
                out, verdicts: str) -> None:
    for phase in phases:
        impl = phase_impl(phase, args, verdicts)
        out.print(f"phase {phase}: {args.rate:g} Hz for {args.seconds:g} s; {impl} ...", markup=False)
        r = _run_phase(phase, args, log_root, domain_id)
        r["impl"] = impl
        results[phase] = r
        if "error" in r:
            out.print(f"  [red]failed[/red]: {r['error']}")
            for name, tail in r.get("log_tails", {}).items():
                out.print(f"  --- {name} ---\n{tail}", markup=False)
        else:
            out.print(f"  sent {r['sent']}, received {r['received']}, lost {r['lost']}; "
                      f"p50 {_ms(r.get('p50_ms'))}, p99 {_ms(r.get('p99_ms'))}, max {_ms(r.get('max_ms'))}"
                      + _hop_text(r))
            inside = _stages_text(r.get("diagnostics") or {})
            if inside:
                out.print(f"  inside: {inside}")
            if not r.get("received"):
                for name, tail in r.get("log_tails", {}).items():
                    out.print(f"  --- {name} ---\n{tail}", markup=False)


def _report(args: argparse.Namespace, results: dict, out, domain_id: int, log_root: Path, load_before: float,
            hog, speed: SpeedRef) -> None:
    from .main import print_json

    def field(phase: str, key: str):
        return results.get(phase, {}).get(key)

    payload = {"robot": args.robot, "rate_hz": args.rate, "seconds": args.seconds, "method": args.method,
               "executor": args.executor, "source": args.source,
               "domain_id": domain_id, "log_dir": str(log_root),
               "sent": field("nodes", "sent"), "received": field("nodes", "received"), "lost": field("nodes", "lost"),
               "p50_ms": field("nodes", "p50_ms"), "p99_ms": field("nodes", "p99_ms"),
               "max_ms": field("nodes", "max_ms"),
               "relay_sent": field("relay", "sent"), "relay_received": field("relay", "received"),
               "relay_lost": field("relay", "lost"),
               "relay_p50_ms": field("relay", "p50_ms"), "relay_p99_ms": field("relay", "p99_ms"),
               "inprocess_sent": field("inprocess", "sent"), "inprocess_received": field("inprocess", "received"),
               "inprocess_lost": field("inprocess", "lost"),
               "inprocess_p50_ms": field("inprocess", "p50_ms"), "inprocess_p99_ms": field("inprocess", "p99_ms")}
    if args.source == "natnet":
        payload["natnet_lost"] = field("nodes", "natnet_lost")
        payload["natnet_skipped"] = field("nodes", "natnet_skipped")
        payload["skeleton_error_mm"] = skeleton_error_mm(args.clip, args.rate)
        payload["latency_from"] = "capture stamp (natnet_bridge) → first /joint_commands with it"
        out.print(f"natnet: lost {payload['lost']} of {payload['sent']} captured frames ({payload['natnet_lost']} "
                  f"before the bridge published them); skeleton error {payload['skeleton_error_mm']:.4f} mm; "
                  f"capture → /joint_commands p50 {_ms(payload['p50_ms'])}, p99 {_ms(payload['p99_ms'])}")
    payload["p50_ratio"] = _ratio(payload["p50_ms"], payload["relay_p50_ms"])
    payload["p99_ratio"] = _ratio(payload["p99_ms"], payload["relay_p99_ms"])
    payload["inprocess_p50_ratio"] = _ratio(payload["inprocess_p50_ms"], payload["relay_p50_ms"])
    payload["inprocess_p99_ratio"] = _ratio(payload["inprocess_p99_ms"], payload["relay_p99_ms"])
    payload["errors"] = {p: r["error"] for p, r in results.items() if "error" in r}
    # how trustworthy the figures are: the machine's load, and how late the probe itself sent (its schedule)
    payload["load_avg_1min"] = [load_before, os.getloadavg()[0]]
    payload["cpus"] = os.cpu_count()
    payload["send_late_p99_ms"] = {p: r.get("send_late_p99_ms") for p, r in results.items()}
    payload["cpu_hog"] = hog.info() if hog is not None else None
    payload.update(speed.fields())
    payload["impl"] = {p: r.get("impl") for p, r in results.items()}
    payload["timing"] = "p50 / p99 over every frame sent in a phase (no best-of: a latency distribution)"
    payload["baseline_ok"], payload["target_met"], why = verdict(payload)
    payload["phases"] = {p: {k: v for k, v in r.items() if k not in ("latencies_ms", "log_tails")
                             and not k.startswith("hop_latencies")} for p, r in results.items()}
    if args.latencies:
        payload["latencies_ms"] = {p: r.get("latencies_ms", []) for p, r in results.items()}
    if payload["p50_ratio"] is not None:
        out.print(f"nodes vs relay: p50 ×{payload['p50_ratio']:.2f} (target ≤ 1.5), p99 ×{payload['p99_ratio']:.2f} "
                  f"(target ≤ 2); lost {payload['lost']}; {why}")
    if payload["load_avg_1min"][0] > (payload["cpus"] or 1):
        out.print(f"[yellow]note[/yellow]: load average {payload['load_avg_1min'][0]:.1f} on {payload['cpus']} CPUs: "
                  "other processes compete, the figures are not the pipeline's own")
    out.print(speed.line())
    out.print(f"logs: {log_root}")
    if args.json:
        print_json(payload)


def _ms(value: float | None) -> str:
    """A latency for the console: 'n/a' when nothing arrived."""
    return "n/a" if value is None else f"{value:.2f} ms"


def _hop_text(r: dict) -> str:
    hops = r.get("hops") or {}
    if not hops:
        return ""
    return "; first arrival p50 " + ", ".join(f"{t} {h['p50_ms']:.2f} ms" for t, h in hops.items()
                                              if h.get("p50_ms") is not None)


STAGES = (  # (node, what it reports per message, label, counts shown beside it)
    ("lwl2_ros/retargeter", "latency_p50_ms", "retargeter {} ms/frame", ("rejected",)),
    ("lwl2_ros/transition_planner", "step_p50_ms", "planner {} ms/step", ("held", "guard_holds")),
    ("lwl2_ros/collision_guard", "check_p50_ms", "guard {} ms/check", ("paced", "rejected")),
)


def _stages_text(diagnostics: dict) -> str:
    """The node processes' own last `/diagnostics`, one clause per stage: its compute per message (p50) and
    what it refused, held or paced."""
    parts = []
    for node, key, label, counts in STAGES:
        values = diagnostics.get(node) or {}
        if key not in values:
            continue
        extra = ", ".join(f"{c} {values[c]}" for c in counts if c in values)
        parts.append(label.format(f"{float(values[key]):.2f}") + (f" ({extra})" if extra else ""))
    return "; ".join(parts)
