"""`lwl2 puppeteer`: the node suite as separate processes (or in one process with `--in-process`), from a
mocap clip or bag to the simulated robot (`pybullet_sim`) or a real one (`robot_driver`, closed loop on the
robot's measured joint states; `--sim-hardware` puts a simulated robot in the real one's place).

Parameters come from `config/<robot>.yaml` (when present), then from a generated params file with this
command's choices (`<log dir>/params.yaml`), then from `--param node.name=value`. The process logs (and rcl's own,
`<log dir>/ros/`) go to `--log-dir`, default `<--out>/logs` (`lwl2_out/puppeteer/logs`): a run leaves nothing in
the home or temporary folders. Downstream nodes start
first; the mocap player waits for the retargeter before it plays. It runs until the clip ends (or for
`--seconds`, looping the clip), or Ctrl-C / SIGTERM, then stops every process: SIGINT, SIGTERM, SIGKILL.

`--namespace /theo_a` starts the whole chain there (`-r __ns:=/theo_a` for every node; the params files' node
keys become `/theo_a/<node>`): its topics are `/theo_a/joint_commands`, ..., its e-stop `/theo_a/lwl2/estop`
(and the global `/lwl2/estop_all`), its services `/theo_a/<node>/estop`; the recording holds those names.
"""

from __future__ import annotations

import argparse
import signal
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

from .common import add_robot_argument, console

SIM_CHAIN = ("mocap_player", "retargeter", "transition_planner", "collision_guard", "pybullet_sim")
KNOWN_NODES = (*SIM_CHAIN, "robot_driver", "recorder")
START_ORDER = ("recorder", "pybullet_sim", "robot_driver", "collision_guard", "transition_planner", "retargeter",
               "mocap_player")
ROBOT_NODES = ("retargeter", "transition_planner", "collision_guard", "pybullet_sim", "robot_driver")
DEFAULT_SOURCE = "humanoid3d_punch"
DEFAULT_OUT = Path("lwl2_out") / "puppeteer"
SIM_HARDWARE = "sim_hardware"  # the node name of the pybullet_sim process that stands in for the robot
SIM_HARDWARE_TOPICS = {"output_topic": "sim_hardware/joint_command", "state_topic": "sim_hardware/joint_states"}
"""Relative: `/sim_hardware/...` in the root namespace, `/theo_a/sim_hardware/...` in `/theo_a`."""
READY = {  # the log line each node writes once it is built (the planner's: once it has /joint_states)
    "recorder": r"\[recorder\]: recording",
    SIM_HARDWARE: r"\[sim_hardware\]: .* in PyBullet",
    "pybullet_sim": r"\[pybullet_sim\]: .* in PyBullet",
    "robot_driver": r"\[robot_driver\]: .* → ",
    "collision_guard": r"\[collision_guard\]: guarding",
    "transition_planner": r"\[transition_planner\]: started from",
    "retargeter": r"\[retargeter\]: method",
}
# a planner without a simulated robot may wait for /joint_states from real hardware: its first line counts
PLANNER_BUILT = r"\[transition_planner\]: robot "


def logged_as(pattern: str, namespace: str | None = "/") -> str:
    """A READY-style pattern (`\\[node\\]: ...`) for a node in `namespace`: rcl names its logger `ns.node`
    there (`[theo_a.collision_guard]: guarding ...`)."""
    import re

    from .processes import check_namespace

    ns = check_namespace(namespace)
    if ns == "/":
        return pattern
    return pattern.replace(r"\[", r"\[" + re.escape(ns.strip("/").replace("/", ".") + "."), 1)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_robot_argument(parser)
    parser.add_argument("--source", default=DEFAULT_SOURCE,
                        help=f"mocap clip (DeepMimic name, BVH file) or skeleton bag (default {DEFAULT_SOURCE})")
    parser.add_argument("--nodes", default=",".join(SIM_CHAIN),
                        help="comma-separated nodes to start (default the sim chain: " + ",".join(SIM_CHAIN)
                        + "; use robot_driver instead of pybullet_sim for a real robot)")
    parser.add_argument("--sim-hardware", action="store_true",
                        help="with robot_driver: a simulated robot (pybullet_sim, DIRECT) in the real robot's place: "
                        "it takes the driver's output and publishes the measured joint states the driver needs (the "
                        "real-robot chain, closed loop, without a robot)")
    parser.add_argument("--model", type=Path, default=None, help="LWL² model folder (default models/<robot>/lwl2)")
    parser.add_argument("--method", choices=("lwl2", "ik"), default=None, help="retargeting method (default lwl2)")
    parser.add_argument("--seconds", type=float, default=None,
                        help="run this long once every node is ready, looping the clip (default: until the clip "
                        "ends, or Ctrl-C)")
    parser.add_argument("--rate", type=float, default=1.0, help="playback speed factor (default 1)")
    parser.add_argument("--domain-id", type=int, default=None, help="ROS_DOMAIN_ID (default: random, printed)")
    parser.add_argument("--namespace", default="/",
                        help="ROS namespace of the whole chain, e.g. /theo_a: its topics become "
                        "/theo_a/joint_commands, ..., its e-stop /theo_a/lwl2/estop (the global /lwl2/estop_all "
                        "stops every chain); default /")
    parser.add_argument("--view", type=int, nargs="?", const=8080, default=None, metavar="PORT",
                        help="also start browser_view: a live 3D view at http://127.0.0.1:PORT (default 8080; "
                        "--param browser_view.host=0.0.0.0 serves every interface)")
    parser.add_argument("--in-process", action="store_true", help="run all nodes in one `suite` process")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help=f"output folder of the run: its logs go to <out>/logs (default {DEFAULT_OUT})")
    parser.add_argument("--log-dir", type=Path, default=None,
                        help="folder of the process logs (default <out>/logs)")
    parser.add_argument("--record", type=Path, default=None,
                        help="record skeletons, targets, /joint_commands and /joint_states to this new bag folder")
    parser.add_argument("--param", action="append", default=[], metavar="NODE.NAME=VALUE",
                        help="set a node parameter (YAML value), e.g. transition_planner.velocity_scale=0.5")
    parser.add_argument("--no-loopback", action="store_true",
                        help="do not load the loopback Fast DDS profile (to reach other machines)")
    parser.add_argument("--tail-s", type=float, default=1.5,
                        help="keep running this long after the clip ended, for the robot to settle (default 1.5)")
    parser.add_argument("--startup-timeout", type=float, default=90.0,
                        help="give up when a node is not ready after this long [s] (default 90)")


def parse_nodes(text: str | Sequence[str]) -> list[str]:
    """The `--nodes` list, checked against the known nodes."""
    from lwl2_ros.core.errors import ConfigError

    names = [n.strip() for n in (text.split(",") if isinstance(text, str) else text) if n.strip()]
    bad = [n for n in names if n not in KNOWN_NODES]
    if bad or not names:
        raise ConfigError(f"--nodes: unknown {bad or 'empty list'}; known nodes: {list(KNOWN_NODES)}")
    if len(set(names)) != len(names):
        raise ConfigError(f"--nodes lists a node twice: {names}")
    return names


def parse_param_overrides(items: Sequence[str]) -> dict[str, dict[str, object]]:
    """`node.name=value` items → {node: {name: value}} (values parsed as YAML)."""
    import yaml

    from lwl2_ros.core.errors import ConfigError

    out: dict[str, dict[str, object]] = {}
    for item in items:
        key, sep, value = item.partition("=")
        node, dot, name = key.partition(".")
        if not sep or not dot or not node or not name:
            raise ConfigError(f"--param {item!r}: expected NODE.NAME=VALUE, e.g. transition_planner.velocity_scale=0.5")
        try:
            out.setdefault(node, {})[name] = yaml.safe_load(value) if value else ""
        except yaml.YAMLError as err:
            raise ConfigError(f"--param {item!r}: the value is not YAML: {err}") from None
    return out


def chain_parameters(nodes: Sequence[str], robot: str, *, model: Path | str | None = None,
                     method: str | None = None, source: str | None = None, loop: bool = False,
                     rate: float = 1.0, record: Path | str | None = None, sim_hardware: bool = False,
                     extra: Mapping[str, Mapping[str, object]] | None = None) -> dict[str, dict[str, object]]:
    """Per-node parameters of a run: the robot for the robot nodes, the model, the source, the recording;
    `sim_hardware`: a pybullet_sim node named `sim_hardware` in the robot's place (on the driver's topics)."""
    per: dict[str, dict[str, object]] = {n: {} for n in nodes}
    for n in nodes:
        if n in ROBOT_NODES:
            per[n]["robot"] = str(robot)
    if sim_hardware:
        if "robot_driver" not in per:
            from lwl2_ros.core.errors import ConfigError

            raise ConfigError("--sim-hardware stands in for the robot the driver drives: add robot_driver to --nodes")
        per[SIM_HARDWARE] = {"robot": str(robot), "publish_description": False}
        per["robot_driver"].update({**SIM_HARDWARE_TOPICS, "output_type": "joint_state", "output_joints": []})
    if "retargeter" in per:
        if model is not None:
            per["retargeter"]["model_dir"] = str(Path(model).resolve())
            per["retargeter"]["fallback_to_ik"] = False  # an explicit model must load
        if method:
            per["retargeter"]["method"] = method
    if "transition_planner" in per and model is not None:
        per["transition_planner"]["model_dir"] = str(Path(model).resolve())
    if "mocap_player" in per:
        src = str(source or DEFAULT_SOURCE)
        if Path(src).exists():
            src = str(Path(src).resolve())
        per["mocap_player"].update({"source": src, "loop": bool(loop), "rate": float(rate),
                                    "wait_for_subscribers": sum(n in per for n in ("retargeter", "recorder")),
                                    "wait_timeout_s": 120.0})
        if "recorder" in per:  # the recorder's own side must have matched the chain's streams too
            streams = {"mocap/skeleton": "mocap_player", "lwl2/target": "retargeter",  # (relative: the chain's)
                       "joint_commands": "collision_guard",
                       "joint_states": "pybullet_sim" if "pybullet_sim" in per else "robot_driver"}
            per["mocap_player"]["wait_for_recorder"] = [t for t, node in streams.items() if node in per]
    if "recorder" in per:
        if record is None:
            from lwl2_ros.core.errors import ConfigError

            raise ConfigError("the recorder node needs a bag folder (--record)")
        per["recorder"]["output"] = str(Path(record).resolve())
    for node, values in (extra or {}).items():
        per.setdefault(node, {}).update(values)
    return per


def node_params_files(robot: str, overrides: Path | None, namespace: str | None = "/",
                      folder: Path | None = None) -> list[Path]:
    """`config/<robot>.yaml` when present, then the run's own params file; in a namespace the config file is a copy
    in `folder` (default the overrides' folder) keyed `/ns/<node>` (`processes.namespaced_params_file`)."""
    from .processes import check_namespace, namespaced_params_file, robot_params_file

    base = robot_params_file(robot)
    if base is not None and check_namespace(namespace) != "/":
        where = folder if folder is not None else (overrides.parent if overrides is not None else None)
        if where is None:
            from lwl2_ros.core.errors import ConfigError

            raise ConfigError("a namespaced run needs a folder for its params files")
        base = namespaced_params_file(base, namespace, where)
    return [p for p in (base, overrides) if p is not None]


def start_chain(group, nodes: Sequence[str], per_node: Mapping[str, Mapping[str, object]], robot: str,
                in_process: bool = False, ready_timeout_s: float = 90.0, namespace: str | None = "/") -> list[str]:
    """Start `nodes` in `group`: downstream first, wait until each is ready (its log line), the player last;
    or one `suite` process (plus the recorder). `per_node`: the run's parameters as `chain_parameters` gives
    them (the player's waits for its subscribers and the recorder included); `namespace`: where every node runs.
    The process names started. ProcessError when a node dies or is not ready within `ready_timeout_s`."""
    from .processes import check_namespace, write_params_file

    ns = check_namespace(namespace)
    per_node = {n: dict(v) for n, v in per_node.items()}
    if in_process and "mocap_player" in per_node:
        per_node["mocap_player"].setdefault("start_delay_s", 1.0)  # the planner starts at the first joint states
    overrides = write_params_file(group.log_dir / "params.yaml", per_node, ns)
    files = node_params_files(robot, overrides, ns, group.log_dir)
    ordered = sorted(nodes, key=lambda n: START_ORDER.index(n) if n in START_ORDER else -1)
    names = []
    if SIM_HARDWARE in per_node:  # the robot first: the driver sends nothing before its joint states
        topics = {**SIM_HARDWARE_TOPICS, **per_node.get("robot_driver", {})}
        group.start_node("pybullet_sim", params_file=files, node_name=SIM_HARDWARE, namespace=ns,
                         remaps={"joint_commands": str(topics["output_topic"]),  # (relative: in any namespace)
                                 "joint_states": str(topics["state_topic"])})
        names.append(SIM_HARDWARE)
        _wait_ready(group, [(SIM_HARDWARE, SIM_HARDWARE)], [SIM_HARDWARE], ready_timeout_s, ns)
    if in_process:  # the recorder is not one of the suite's nodes: its own process
        if "recorder" in nodes:
            group.start_node("recorder", params_file=files, namespace=ns)
            names.append("recorder")
        suite = [n for n in ordered if n != "recorder"]
        group.start_node("suite", params_file=files, args=["--nodes", ",".join(suite)], namespace=ns)
        names.append("suite")
        waits = [(("suite" if n != "recorder" else n), n) for n in ordered if n != "mocap_player"]
    else:
        waits = []
        for node in ordered:
            if node == "mocap_player":
                _wait_ready(group, waits, nodes, ready_timeout_s, ns)
                waits = []
            group.start_node(node, params_file=files, namespace=ns)
            names.append(node)
            if node != "mocap_player":
                waits.append((node, node))
    _wait_ready(group, waits, nodes, ready_timeout_s, ns)
    return names


def start_view(group, params: Mapping[str, object], timeout_s: float, namespace: str = "/") -> str:
    """Start the browser_view node beside the chain, wait until it serves, print and return its URL."""
    from .processes import ProcessError

    group.start_node("browser_view", params, namespace=namespace)
    if not group.wait_for_log("browser_view", logged_as(r"\[browser_view\]: view of", namespace), timeout_s):
        child = group.get("browser_view")
        raise ProcessError(f"browser_view is not serving after {timeout_s:g} s (log {child.log_path}):\n"
                           f"{child.tail(15)}")
    url = f"http://{params.get('host', '127.0.0.1')}:{params['port']}"
    console().print(f"live view: {url}")
    return url


def _wait_ready(group, waits: Sequence[tuple[str, str]], nodes: Sequence[str], timeout_s: float,
                namespace: str = "/") -> None:
    """Wait for each (process, node) readiness line (as logged in `namespace`); raise ProcessError naming the ones
    that never came."""
    from .processes import ProcessError

    started = time.monotonic()
    deadline = started + timeout_s
    for process, node in waits:
        pattern = READY.get(node)
        if node == "transition_planner" and "pybullet_sim" not in nodes:
            pattern = PLANNER_BUILT
        if pattern is None:
            continue
        if not group.wait_for_log(process, logged_as(pattern, namespace), max(0.0, deadline - time.monotonic())):
            child = group.get(process)
            state = f"exited with code {child.returncode}" if not child.alive() else "not ready"
            raise ProcessError(f"{node} {state} after {time.monotonic() - started:.1f} s (log {child.log_path}):\n"
                               f"{child.tail(15)}")


def player_log(group, in_process: bool) -> str:
    """The name of the process whose log carries the mocap player's lines."""
    return "suite" if in_process else "mocap_player"


class StopRequested(Exception):
    """Ctrl-C or SIGTERM (`StopSignals`): stop the child processes cleanly (the puppeteer and `lwl2 demo`)."""


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.core.errors import ConfigError

    from .main import print_json
    from .processes import ProcessError, ProcessGroup, check_namespace

    nodes = parse_nodes(args.nodes)
    try:
        namespace = check_namespace(args.namespace)
    except ProcessError as err:
        raise ConfigError(f"--namespace: {err}") from None
    if args.seconds is not None and not args.seconds > 0:
        raise ConfigError(f"--seconds must be > 0, got {args.seconds}")
    if args.record is not None and "recorder" not in nodes:
        nodes.append("recorder")
    if "pybullet_sim" in nodes and "robot_driver" in nodes:
        raise ConfigError("--nodes: start pybullet_sim or robot_driver, not both (both would publish /joint_states)")
    out = console()
    per_node = chain_parameters(nodes, args.robot, model=args.model, method=args.method, source=args.source,
                                loop=args.seconds is not None, rate=args.rate, record=args.record,
                                sim_hardware=args.sim_hardware, extra=parse_param_overrides(args.param))
    group = ProcessGroup(log_folder(args), domain_id=args.domain_id, loopback=not args.no_loopback)
    stop = StopSignals()
    started = time.monotonic()
    reason = "?"
    try:
        with group:
            view = per_node.pop("browser_view", {})
            if args.view is not None:
                view = {"robot": args.robot, "port": args.view, **view}
                start_view(group, view, args.startup_timeout, namespace)
            names = start_chain(group, nodes, per_node, args.robot, args.in_process, args.startup_timeout, namespace)
            out.print(f"ROS_DOMAIN_ID={group.domain_id}; namespace {namespace}; started {', '.join(names)}"
                      + (f" ({', '.join(nodes)} in one process)" if args.in_process else "")
                      + f"; logs in {group.log_dir}")
            stop.polled()  # from here the supervisor looks at the flag: no exception at a random point
            reason = _supervise(group, nodes, args, stop, namespace)
            out.print(f"stopping: {reason}")
    except (KeyboardInterrupt, StopRequested):
        reason = "interrupted"
    finally:
        stop.restore()
        if reason == "interrupted":
            out.print(f"interrupted ({stop.requested or 'SIGINT'}): stopping")
        group.stop_all()
    codes = {c.name: c.returncode for c in group.children.values()}
    how = {c.name: c.stopped_by or "exited" for c in group.children.values()}
    failed = reason.startswith("exited")
    out.print("exit codes: " + ", ".join(f"{n} {c} ({how[n]})" for n, c in codes.items()))
    if args.json:
        print_json({"nodes": nodes, "in_process": bool(args.in_process), "domain_id": group.domain_id,
                    "namespace": namespace,
                    "log_dir": str(group.log_dir), "seconds": time.monotonic() - started, "reason": reason,
                    "exit_codes": codes, "stopped_by": how,
                    "record": str(args.record) if args.record is not None else None})
    return 1 if failed else 0


def log_folder(args: argparse.Namespace) -> Path:
    """`--log-dir`, else `<--out>/logs`."""
    return args.log_dir if args.log_dir is not None else Path(args.out) / "logs"


class StopSignals:
    """Ctrl-C (SIGINT) and SIGTERM while the puppeteer or `lwl2 demo` runs: both are handled explicitly,
    unblocked and not ignored even when the parent left them so (a shell's background job ignores SIGINT).
    While the children start, a signal raises `StopRequested` at once; once `polled()`, it only sets
    `requested`, which the supervisor checks every 0.1 s — an exception raised at a random point of the
    supervisor's loop could land inside `subprocess` bookkeeping. `restore()` puts the previous handlers back."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.requested = ""  # the signal's name once one came
        self._raise = True
        if hasattr(signal, "pthread_sigmask"):
            signal.pthread_sigmask(signal.SIG_UNBLOCK, self.SIGNALS)
        self._previous = {sig: signal.signal(sig, self._handle) for sig in self.SIGNALS}

    def _handle(self, signum, frame) -> None:
        self.requested = signal.Signals(signum).name
        if self._raise:
            raise StopRequested()

    def polled(self) -> None:
        """From now on a signal only sets `requested` (a signal that came before raises here)."""
        self._raise = False
        if self.requested:
            raise StopRequested()

    def restore(self) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)


def _supervise(group, nodes: Sequence[str], args: argparse.Namespace, stop: StopSignals,
               namespace: str = "/") -> str:
    """Wait until the run is over (or a stop signal came: raises `StopRequested`); why it ended."""
    start = time.monotonic()
    log_name = player_log(group, args.in_process)
    has_player = "mocap_player" in nodes
    playing = r"\[mocap_player\]: playing"
    clock: float | None = None if has_player else start  # --seconds counts from the player's first frame
    finished_at: float | None = None
    while True:
        time.sleep(0.1)
        if stop.requested:
            raise StopRequested()
        now = time.monotonic()
        dead = group.dead()
        if dead:
            return "exited: " + "; ".join(f"{c.name} exited with code {c.returncode} after {now - start:.1f} s (log "
                                          f"{c.log_path}):\n{c.tail(15)}" for c in dead)
        if args.seconds is not None:
            if clock is None and _log_has(group, log_name, logged_as(playing, namespace)):
                clock = now
            if clock is None and now - start > args.startup_timeout:
                return f"exited: the player did not start playing within {args.startup_timeout:g} s"
            if clock is not None and now - clock >= args.seconds:
                return f"ran {args.seconds:g} s (from the first frame; {now - start:.1f} s in all)"
            continue
        if not has_player:
            continue  # until Ctrl-C
        if finished_at is None and _log_has(group, log_name, logged_as(r"\[mocap_player\]: finished", namespace)):
            finished_at = now
        if finished_at is not None and now - finished_at >= args.tail_s:
            return "the clip ended"
        if finished_at is None and now - start > args.startup_timeout + _clip_seconds(args):
            return "exited: the clip did not finish in time"


def _log_has(group, name: str, pattern: str) -> bool:
    import re

    return bool(re.search(pattern, group.get(name).log()))


def _clip_seconds(args: argparse.Namespace) -> float:
    """An upper bound of one pass of the source [s] (for the time-out only)."""
    cached = getattr(args, "_clip_s", None)
    if cached is not None:
        return cached
    seconds = 600.0
    try:
        from lwl2_ros.io.mocap import load_clip

        skel = load_clip(args.source)
        seconds = skel.n_frames / skel.fps / max(args.rate, 1e-3)
    except Exception:  # noqa: BLE001 - a bag or an odd source: keep the generous bound
        pass
    args._clip_s = seconds
    return seconds
