"""Node processes for `lwl2 puppeteer`, `lwl2 bench pipeline`, `lwl2 demo` and the end-to-end tests.

A `ProcessGroup` starts `python -m lwl2_ros.nodes.<name> --ros-args ...` children with an environment that
carries `ROS_DOMAIN_ID` and the loopback Fast DDS profile (`FASTRTPS_DEFAULT_PROFILES_FILE`), writes each
child's stdout and stderr to `<log_dir>/<name>.log`, and stops them: SIGINT, then SIGTERM, then SIGKILL,
each after a bounded wait (rclpy processes can ignore SIGTERM). Children run in their own sessions (a
terminal's Ctrl-C reaches only us, and we stop them in order) and are signalled as process groups; on
Linux they also get SIGKILL when the parent dies (PR_SET_PDEATHSIG, set by a tiny launcher that then
execs the command, so the pid is the node's), so no run leaves orphans.

No rclpy here: the parent process takes no part in the DDS graph.
"""

from __future__ import annotations

import atexit
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
import weakref
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.share_dirs import share_dirs

PROFILE_NAME = "fastdds_loopback.xml"
TWO_MACHINES_PROFILE = "fastdds_two_machines.xml"
STOP_WAITS_S = (5.0, 3.0, 3.0)
"""Default waits after SIGINT, after SIGTERM and after SIGKILL [s]."""


class ProcessError(Lwl2Error):
    """A node process that could not start, died early, or a bad process-group request."""


# ------------------------------------------------------------------------------------------ environment
def package_root() -> Path:
    """The folder holding the `lwl2_ros` package (the repository root in a checkout)."""
    return Path(__file__).resolve().parents[2]


def config_dirs() -> list[Path]:
    """Where `config/` files are looked for: the package's `config/` wherever it is installed (`share_dirs`)."""
    return share_dirs("config")


def config_file(name: str) -> Path | None:
    """The first `config/<name>` found in `config_dirs()`, or None."""
    for d in config_dirs():
        if (d / name).is_file():
            return d / name
    return None


def fastdds_profile() -> Path:
    """The loopback Fast DDS profile (`config/fastdds_loopback.xml`)."""
    path = config_file(PROFILE_NAME)
    if path is None:
        raise ProcessError(f"cannot find {PROFILE_NAME} in {[str(d) for d in config_dirs()]}")
    return path


def write_two_machines_profile(path: Path | str, interface: str, peers: Sequence[str] = ()) -> Path:
    """This machine's copy of `config/fastdds_two_machines.xml`: UDPv4 on `interface` only (this PC's IPv4
    address on the LAN), unicast initial peers `interface` + `peers` (the other PCs); returns `path`."""
    import ipaddress
    import xml.etree.ElementTree as ET

    addresses = []
    for a in (interface, *peers):
        try:
            addresses.append(str(ipaddress.IPv4Address(a)))
        except ValueError:
            raise ProcessError(f"not an IPv4 address: {a!r} (the profile's transport is UDPv4)") from None
    addresses = list(dict.fromkeys(addresses))
    source = config_file(TWO_MACHINES_PROFILE)
    if source is None:
        raise ProcessError(f"cannot find {TWO_MACHINES_PROFILE} in {[str(d) for d in config_dirs()]}")
    ns = "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"
    ET.register_namespace("", ns)
    tree = ET.parse(source)
    q = f"{{{ns}}}"
    for white in tree.iter(f"{q}interfaceWhiteList"):
        white.clear()
        ET.SubElement(white, f"{q}address").text = addresses[0]
    for peer_list in tree.iter(f"{q}initialPeersList"):
        peer_list.clear()
        for a in addresses:
            udp = ET.SubElement(ET.SubElement(peer_list, f"{q}locator"), f"{q}udpv4")
            ET.SubElement(udp, f"{q}address").text = a
    tree.getroot().insert(0, ET.Comment(f" {TWO_MACHINES_PROFILE} for this PC: UDPv4 on {addresses[0]} only, "
                                        f"initial peers {', '.join(addresses)} "))
    ET.indent(tree, space="  ")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tree.write(path, encoding="UTF-8", xml_declaration=True)
    return path


def profile_env(profile: Path | str) -> dict[str, str]:
    """The variables that make rclpy processes load Fast DDS profile `profile` as it is (the discovery range
    SUBNET: rmw_fastrtps then adds nothing of its own); for `ProcessGroup(loopback=False, env=...)`."""
    path = str(Path(profile).resolve())
    return {"FASTRTPS_DEFAULT_PROFILES_FILE": path, "FASTDDS_DEFAULT_PROFILES_FILE": path,
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}


def robot_params_file(robot: str) -> Path | None:
    """`config/<robot>.yaml` (ROS params layout) when there is one."""
    return config_file(f"{Path(robot).name}.yaml")


def random_domain_id(rng: random.Random | None = None) -> int:
    """A ROS_DOMAIN_ID for one run: 1..101 (Fast DDS ports stay below 65535 for ids up to 232)."""
    return (rng or random.SystemRandom()).randint(1, 101)


def ros_env(domain_id: int, loopback: bool = True, base: Mapping[str, str] | None = None,
            log_dir: Path | str | None = None) -> dict[str, str]:
    """The environment of a node process: `base` (default os.environ) with ROS_DOMAIN_ID and, with
    `loopback`, FASTRTPS_DEFAULT_PROFILES_FILE; unbuffered Python output so logs are current; with `log_dir`,
    ROS_LOG_DIR = `<log_dir>/ros` (rcl's own log files go there instead of `~/.ros/log`)."""
    if not 0 <= int(domain_id) <= 232:
        raise ProcessError(f"ROS_DOMAIN_ID must be in 0..232, got {domain_id}")
    env = dict(os.environ if base is None else base)
    env["ROS_DOMAIN_ID"] = str(int(domain_id))
    if log_dir is not None:
        env["ROS_LOG_DIR"] = str(Path(log_dir).resolve() / "ros")
    env["PYTHONUNBUFFERED"] = "1"
    env["RCUTILS_COLORIZED_OUTPUT"] = "0"
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    env.pop("ROS_LOCALHOST_ONLY", None)
    if loopback:
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(fastdds_profile())
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = env["FASTRTPS_DEFAULT_PROFILES_FILE"]  # Fast DDS 3 reads this one
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


def param_value(value: object) -> str:
    """One `-p name:=value` value in ROS YAML syntax."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value) if isinstance(value, int) else repr(float(value))
    if isinstance(value, str):
        # quote what YAML would read as another type (numbers, booleans, empty) or that has YAML syntax
        if value == "" or re.fullmatch(r"[-+]?[\d.eE+-]+|true|false|yes|no|on|off|null|~", value, re.I) or \
                re.search(r"[:#\[\]{},&*!|>'\"%@`]", value) or value != value.strip():
            return "'" + value.replace("'", "''") + "'"
        return value
    if isinstance(value, list | tuple):
        return "[" + ", ".join(param_value(v) for v in value) + "]"
    raise ProcessError(f"cannot pass a parameter of type {type(value).__name__}: {value!r}")


ParamsFiles = Path | str | Sequence[Path | str] | None


def check_namespace(namespace: str | None) -> str:
    """A ROS namespace, fully qualified: None, "" and "/" are the root "/", "theo_a" is "/theo_a"; ProcessError
    for a name ROS refuses (tokens of letters, digits and '_', not starting with a digit)."""
    ns = "/" + (namespace or "").strip("/")
    if ns != "/" and not re.fullmatch(r"(/[A-Za-z_][A-Za-z0-9_]*)+", ns):
        raise ProcessError(f"bad ROS namespace {namespace!r}: tokens of letters, digits and '_' (not starting with "
                           f"a digit), separated by '/', e.g. /theo_a")
    return ns


def namespaced(name: str, namespace: str | None = "/") -> str:
    """The fully qualified name of topic `name` in `namespace`, as rcl expands it (without `~` or remapping):
    `namespaced("joint_commands", "/theo_a")` is `/theo_a/joint_commands`; absolute names stay as they are."""
    if name.startswith("/"):
        return name
    return f"{check_namespace(namespace).rstrip('/')}/{name}"


def node_key(node: str, namespace: str | None = "/") -> str:
    """The key of node `node` in a params file: `node` in the root namespace, `/ns/node` in another (a plain key
    only reaches nodes of the root namespace)."""
    ns = check_namespace(namespace)
    return node if ns == "/" or node.startswith("/") else f"{ns}/{node}"


def write_params_file(path: Path | str, per_node: Mapping[str, Mapping[str, object]],
                      namespace: str | None = "/") -> Path:
    """A ROS params file (`node: ros__parameters: {...}`, keys `/ns/node` in a namespace) of per-node values;
    returns its path."""
    import yaml

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {node_key(node, namespace): {"ros__parameters": {k: (list(v) if isinstance(v, tuple) else v)
                                                           for k, v in values.items()}}
           for node, values in per_node.items() if values}
    path.write_text(yaml.safe_dump(doc, sort_keys=False) if doc else "{}\n")
    return path


def namespaced_params_file(source: Path | str, namespace: str | None, folder: Path | str) -> Path:
    """`source` itself in the root namespace; in another, a copy in `folder` whose plain node keys are `/ns/node`
    (keys that are already absolute or wildcards stay), so its values reach the nodes there."""
    import yaml

    ns = check_namespace(namespace)
    if ns == "/":
        return Path(source)
    doc = yaml.safe_load(Path(source).read_text()) or {}
    if not isinstance(doc, dict):
        raise ProcessError(f"{source}: not a ROS params file (a mapping of node names)")
    out = Path(folder) / f"{Path(source).stem}{ns.replace('/', '.')}.yaml"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(yaml.safe_dump({node_key(str(k), ns): v for k, v in doc.items()}, sort_keys=False))
    return out


def node_argv(node: str, params: Mapping[str, object] | None = None, params_file: ParamsFiles = None,
              node_name: str | None = None, remaps: Mapping[str, str] | None = None,
              python: str | None = None, args: Sequence[str] = (), namespace: str | None = None) -> list[str]:
    """`python -m lwl2_ros.nodes.<node> --ros-args [--params-file F]... [-r __node:=N] [-r __ns:=NS] [-r a:=b]
    [-p k:=v]...` (later params files override earlier ones, `-p` overrides them all; `__ns` only outside the root
    namespace); `args` go before `--ros-args`."""
    if not re.fullmatch(r"[a-z_][a-z0-9_]*", node):
        raise ProcessError(f"node module name must be a Python identifier, got {node!r}")
    argv = [python or sys.executable, "-m", f"lwl2_ros.nodes.{node}", *args, "--ros-args"]
    files = [params_file] if isinstance(params_file, str | Path) else list(params_file or [])
    for f in files:
        argv += ["--params-file", str(f)]
    if node_name:
        argv += ["-r", f"__node:={node_name}"]
    ns = check_namespace(namespace)
    if ns != "/":
        argv += ["-r", f"__ns:={ns}"]
    for a, b in (remaps or {}).items():
        argv += ["-r", f"{a}:={b}"]
    for k, v in (params or {}).items():
        argv += ["-p", f"{k}:={param_value(v)}"]
    return argv


# ------------------------------------------------------------------------------------------ children
_LAUNCHER = """
import ctypes, os, signal, sys
try:
    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG: die with the parent
except (OSError, AttributeError):
    pass
if os.getppid() != int(sys.argv[1]):  # the parent died before prctl took effect
    os._exit(1)
for sig in (signal.SIGINT, signal.SIGTERM):
    signal.signal(sig, signal.SIG_DFL)
os.execvpe(sys.argv[2], sys.argv[2:], os.environ)
"""
"""Exec'd between fork and the real command (instead of a preexec_fn, which is unsafe with threads): the
child gets SIGKILL when its parent dies (Linux) and default SIGINT/SIGTERM handling."""


def launch_argv(argv: Sequence[str]) -> list[str]:
    if not sys.platform.startswith("linux"):
        return list(argv)
    return [sys.executable, "-I", "-S", "-c", _LAUNCHER, str(os.getpid()), *argv]


@dataclass
class Child:
    """One started process: its name, command, log file and Popen handle."""

    name: str
    argv: list[str]
    log_path: Path
    popen: subprocess.Popen
    env: dict[str, str] = field(repr=False, default_factory=dict)
    started: float = field(default_factory=time.monotonic)
    stopped_by: str = ""  # "", "SIGINT", "SIGTERM", "SIGKILL" (the last signal it needed)

    @property
    def pid(self) -> int:
        return self.popen.pid

    @property
    def returncode(self) -> int | None:
        return self.popen.poll()

    def alive(self) -> bool:
        return self.popen.poll() is None

    def log(self) -> str:
        """Everything the child has written so far."""
        try:
            return self.log_path.read_text(errors="replace")
        except OSError:
            return ""

    def tail(self, lines: int = 20) -> str:
        return "\n".join(self.log().splitlines()[-lines:])


_LIVE_GROUPS: weakref.WeakSet[ProcessGroup] = weakref.WeakSet()


def _stop_live_groups() -> None:
    for group in list(_LIVE_GROUPS):
        group.close()


atexit.register(_stop_live_groups)


class ProcessGroup:
    """Node processes started and stopped together; a context manager (leaving it stops them all).

    Args:
        log_dir: folder of the `<name>.log` files and of rcl's own logs (`ros/`); None: a new temporary folder,
            removed again when the group is closed (leaving the `with` block, `close()`, or at exit).
        domain_id: ROS_DOMAIN_ID of every child (a random one if None).
        loopback: load the loopback Fast DDS profile.
        stop_waits_s: waits after SIGINT, SIGTERM and SIGKILL [s].
        env: extra environment variables for every child.
    """

    def __init__(self, log_dir: Path | str | None = None, domain_id: int | None = None, loopback: bool = True,
                 stop_waits_s: Sequence[float] = STOP_WAITS_S, env: Mapping[str, str] | None = None):
        if len(stop_waits_s) != 3 or any(w < 0 for w in stop_waits_s):
            raise ProcessError(f"stop_waits_s needs 3 non-negative waits (SIGINT, SIGTERM, SIGKILL), got "
                               f"{list(stop_waits_s)}")
        self._temporary = log_dir is None  # our own temporary folder: removed by close()
        self.log_dir = Path(log_dir) if log_dir is not None else Path(tempfile.mkdtemp(prefix="lwl2_logs_"))
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.domain_id = random_domain_id() if domain_id is None else int(domain_id)
        self.env = ros_env(self.domain_id, loopback, log_dir=self.log_dir)
        self.env.update(env or {})
        self.stop_waits_s = tuple(float(w) for w in stop_waits_s)
        self.children: dict[str, Child] = {}
        self._lock = threading.Lock()
        _LIVE_GROUPS.add(self)

    # ------------------------------------------------------------------ starting
    def start(self, name: str, argv: Sequence[str], env: Mapping[str, str] | None = None,
              cwd: Path | str | None = None) -> Child:
        """Start `argv` as child `name` (a name in use by a live child is refused; a dead one is replaced).

        Call it from a thread that outlives the child (the main thread): Linux delivers the parent-death
        signal when the thread that started the child exits."""
        if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
            raise ProcessError(f"process name must be letters, digits, '_', '.', '-', got {name!r}")
        with self._lock:
            old = self.children.get(name)
            if old is not None and old.alive():
                raise ProcessError(f"process {name!r} is running already (pid {old.pid}); stop it first")
            log_path = self.log_dir / f"{name}.log"
            full_env = dict(self.env)
            full_env.update(env or {})
            mode = "ab" if old is not None else "wb"  # a restart appends to the same log
            with open(log_path, mode) as log:
                if old is not None:
                    log.write(f"\n----- restarted at {time.strftime('%H:%M:%S')} -----\n".encode())
                    log.flush()
                try:
                    popen = subprocess.Popen(launch_argv(argv), stdin=subprocess.DEVNULL, stdout=log,
                                             stderr=subprocess.STDOUT, env=full_env, cwd=cwd,
                                             start_new_session=True)
                except OSError as err:
                    raise ProcessError(f"cannot start {name}: {argv[0]}: {err}") from None
            child = Child(name, list(argv), log_path, popen, full_env)
            self.children[name] = child
            return child

    def start_node(self, node: str, params: Mapping[str, object] | None = None, *, name: str | None = None,
                   params_file: ParamsFiles = None, node_name: str | None = None,
                   remaps: Mapping[str, str] | None = None, env: Mapping[str, str] | None = None,
                   args: Sequence[str] = (), namespace: str | None = None) -> Child:
        """Start `python -m lwl2_ros.nodes.<node> [args] --ros-args ...` in `namespace` (see `node_argv`)."""
        argv = node_argv(node, params, params_file, node_name, remaps, args=args, namespace=namespace)
        return self.start(name or node_name or node, argv, env=env)

    def restart(self, name: str) -> Child:
        """Stop child `name` (if running) and start it again with the same command and environment."""
        old = self.get(name)
        self.stop(name)
        return self.start(name, old.argv, env=old.env)

    # ------------------------------------------------------------------ looking
    def get(self, name: str) -> Child:
        try:
            return self.children[name]
        except KeyError:
            raise ProcessError(f"no process {name!r}; started: {sorted(self.children) or 'none'}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.children

    def alive(self, name: str) -> bool:
        return name in self.children and self.children[name].alive()

    def dead(self) -> list[Child]:
        """Children that have exited (on their own or stopped)."""
        return [c for c in self.children.values() if not c.alive()]

    def check_alive(self, names: Iterable[str] | None = None) -> None:
        """Raise ProcessError naming each child (of `names`, default all) that has exited, with its log tail."""
        picked = [self.get(n) for n in names] if names is not None else list(self.children.values())
        gone = [c for c in picked if not c.alive()]
        if gone:
            raise ProcessError("; ".join(f"{c.name} exited with code {c.returncode}; log {c.log_path}:\n{c.tail()}"
                                         for c in gone))

    def wait_for_log(self, name: str, pattern: str, timeout_s: float, poll_s: float = 0.05,
                     since: int = 0) -> re.Match | None:
        """Wait until child `name`'s log (from character `since`) matches regex `pattern`; None on timeout
        or when the child exits without it."""
        child = self.get(name)
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        while True:
            found = regex.search(child.log()[since:])
            if found:
                return found
            if not child.alive() or time.monotonic() >= deadline:
                found = regex.search(child.log()[since:])
                return found
            time.sleep(poll_s)

    def wait(self, name: str, timeout_s: float) -> int | None:
        """Wait for child `name` to exit on its own; its exit code, or None on timeout."""
        try:
            return self.get(name).popen.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            return None

    # ------------------------------------------------------------------ stopping
    def signal(self, name: str, sig: int) -> None:
        """Send `sig` to child `name`'s process group (nothing if it has exited)."""
        _signal_group(self.get(name), sig)

    def stop(self, name: str, waits_s: Sequence[float] | None = None) -> int | None:
        """Stop child `name`: SIGINT, SIGTERM, SIGKILL after bounded waits; its exit code."""
        self._stop([self.get(name)], waits_s)
        return self.get(name).returncode

    def stop_all(self, waits_s: Sequence[float] | None = None) -> dict[str, int | None]:
        """Stop every child at once (signals to all, one shared wait per stage); name → exit code."""
        self._stop(list(self.children.values()), waits_s)
        return {n: c.returncode for n, c in self.children.items()}

    def _stop(self, children: list[Child], waits_s: Sequence[float] | None) -> None:
        waits = tuple(waits_s) if waits_s is not None else self.stop_waits_s
        stages = ((signal.SIGINT, "SIGINT", waits[0]), (signal.SIGTERM, "SIGTERM", waits[1]),
                  (signal.SIGKILL, "SIGKILL", waits[2]))
        for sig, label, wait_s in stages:
            live = [c for c in children if c.alive()]
            if not live:
                break
            for c in live:
                _signal_group(c, sig)
                c.stopped_by = label
            deadline = time.monotonic() + wait_s
            for c in live:
                try:
                    c.popen.wait(timeout=max(0.0, deadline - time.monotonic()))
                except subprocess.TimeoutExpired:
                    pass
        for c in children:  # the session leader is gone: make sure nothing it started lingers
            if c.stopped_by:
                _signal_group(c, signal.SIGKILL, leader_too=False)

    def close(self) -> None:
        """Stop every child; a temporary log folder (no `log_dir` given) is removed with its logs."""
        self.stop_all()
        if self._temporary:
            import shutil

            shutil.rmtree(self.log_dir, ignore_errors=True)

    def __enter__(self) -> ProcessGroup:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - a forgotten group still stops its children
        try:
            self.close()
        except Exception:
            pass


def _signal_group(child: Child, sig: int, leader_too: bool = True) -> None:
    """Signal the child's process group (its session); fall back to the child alone."""
    if leader_too and child.popen.poll() is not None:
        return
    try:
        os.killpg(child.pid, sig)
    except ProcessLookupError:
        pass
    except PermissionError:
        if leader_too:
            try:
                child.popen.send_signal(sig)
            except ProcessLookupError:
                pass


def main(argv: Sequence[str] | None = None) -> int:
    """`python -m lwl2_ros.cli.processes two-machines-profile --interface IP --peer IP -o FILE`."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m lwl2_ros.cli.processes",
                                     description="write this machine's Fast DDS profile for a chain on two machines")
    sub = parser.add_subparsers(dest="command", required=True)
    two = sub.add_parser("two-machines-profile", help="config/fastdds_two_machines.xml for this PC's addresses")
    two.add_argument("--interface", required=True, help="this PC's IPv4 address on the LAN")
    two.add_argument("--peer", action="append", default=[], help="another PC's IPv4 address (repeat for each)")
    two.add_argument("-o", "--output", required=True, help="the profile file to write")
    args = parser.parse_args(argv)
    try:
        print(write_two_machines_profile(args.output, args.interface, args.peer))
    except ProcessError as err:
        parser.error(str(err))
    return 0


if __name__ == "__main__":
    sys.exit(main())
