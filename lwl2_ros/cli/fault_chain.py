"""The node processes of one `lwl2 bench faults` chain, the recorder, the injector, and the bench's hold on
them: commands to the injector (files), kill -9 and restart, SIGSTOP/SIGCONT, crash detection.

Chains (both start from the injector's skeleton stream, in place of mocap_player):
- `sim`: retargeter → transition_planner → collision_guard → pybullet_sim (on `/joint_commands`);
- `driver`: retargeter → transition_planner → collision_guard → robot_driver → `/<robot>/joint_command`,
  with pybullet_sim as the hardware behind it (its commands and joint states remapped to the driver's
  output and `state_topic`: a closed loop).
No rclpy here: the bench process takes no part in the DDS graph.
"""

from __future__ import annotations

import json
import os
import signal
import time
from dataclasses import dataclass, field
from pathlib import Path

from lwl2_ros.core.errors import Lwl2Error

from .processes import ProcessGroup, random_domain_id, write_params_file
from .puppeteer import READY, chain_parameters, node_params_files

CHAINS = ("sim", "driver")
CORE_NODES = ("retargeter", "transition_planner", "collision_guard")
START_ORDER = ("fault_recorder", "pybullet_sim", "robot_driver", "collision_guard", "transition_planner",
               "retargeter")
READY_LINES = {**READY, "fault_recorder": r"\[fault_recorder\]: recording",
               "fault_injector": r"\[fault_injector\]: injecting"}


class ChainError(Lwl2Error):
    """A chain that cannot start or an injector command that failed."""


def driver_output(robot: str) -> str:
    return f"/{Path(robot).name}/joint_command"


def hardware_states(robot: str) -> str:
    return f"/{Path(robot).name}/hardware_joint_states"


@dataclass
class Chain:
    """One chain's processes on its own ROS domain; `events` are (time [ns], what, process)."""

    kind: str
    robot: str
    log_dir: Path
    rate: float
    clip: str = "humanoid3d_punch"
    ready_timeout_s: float = 120.0
    record_inputs: bool = False  # also record /lwl2/planned and /mocap/skeleton (for a closer look; more load)
    group: ProcessGroup | None = None
    events: list[tuple[int, str, str]] = field(default_factory=list)
    expected_down: set[str] = field(default_factory=set)
    paused: set[str] = field(default_factory=set)
    crashed: list[tuple[int, str, int | None]] = field(default_factory=list)
    _seq: int = 0

    @property
    def nodes(self) -> list[str]:
        return [*CORE_NODES, "pybullet_sim"] + (["robot_driver"] if self.kind == "driver" else [])

    @property
    def driver_topic(self) -> str:
        return driver_output(self.robot) if self.kind == "driver" else ""

    @property
    def recording(self) -> Path:
        return self.log_dir / "recording.npz"

    @property
    def command_dir(self) -> Path:
        return self.log_dir / "injector"

    # ------------------------------------------------------------------ starting and stopping
    def start(self, progress=print) -> None:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.command_dir.mkdir(parents=True, exist_ok=True)
        self.group = ProcessGroup(self.log_dir, domain_id=random_domain_id(), stop_waits_s=(5.0, 3.0, 3.0))
        per = chain_parameters(list(self.nodes), self.robot)
        remaps: dict[str, dict[str, str]] = {}
        if self.kind == "driver":
            per["robot_driver"].update({"output_topic": driver_output(self.robot),
                                        "state_topic": hardware_states(self.robot)})
            per["pybullet_sim"]["publish_description"] = False
            remaps["pybullet_sim"] = {"/joint_commands": driver_output(self.robot),
                                      "/joint_states": hardware_states(self.robot)}
        # what the analysis needs: the two judged streams, the targets (tags, delivery), the measured states
        topics = ["/joint_commands", "/lwl2/target", "/joint_states"]
        types = ["sensor_msgs/msg/JointState"] * 3
        if self.record_inputs:
            topics += ["/lwl2/planned", "/mocap/skeleton"]
            types += ["sensor_msgs/msg/JointState", "geometry_msgs/msg/PoseArray"]
        if self.driver_topic:
            topics.append(self.driver_topic)
            types.append("sensor_msgs/msg/JointState")
        per["fault_recorder"] = {"output": str(self.recording), "topics": topics, "types": types,
                                 "stamp_only": ["/mocap/skeleton"]}
        per["fault_injector"] = {"robot": str(self.robot), "command_dir": str(self.command_dir),
                                 "rate": float(self.rate), "clip": self.clip, "driver_output": self.driver_topic,
                                 "estop_nodes": ["transition_planner", "collision_guard", "pybullet_sim"]
                                 + (["robot_driver"] if self.kind == "driver" else [])}
        files = node_params_files(self.robot, write_params_file(self.log_dir / "params.yaml", per))
        self._files = files
        for name in sorted(["fault_recorder", *self.nodes], key=START_ORDER.index):
            self.group.start_node(name, params_file=files, remaps=remaps.get(name))
            self._event("start", name)
        self._wait_ready(["fault_recorder", *self.nodes], progress)
        self.group.start_node("fault_injector", params_file=files)
        self._event("start", "fault_injector")
        self._wait_ready(["fault_injector"], progress)
        self.call("ping")

    def _wait_ready(self, names: list[str], progress, since: dict[str, int] | None = None) -> None:
        deadline = time.monotonic() + self.ready_timeout_s
        for name in names:
            pattern = READY_LINES.get(name)
            if pattern is None:
                continue
            left = max(0.0, deadline - time.monotonic())
            if not self.group.wait_for_log(name, pattern, left, since=(since or {}).get(name, 0)):
                child = self.group.get(name)
                state = f"exited with code {child.returncode}" if not child.alive() else "not ready"
                raise ChainError(f"{self.kind} chain: {name} {state} after {self.ready_timeout_s:g} s "
                                 f"(log {child.log_path}):\n{child.tail(15)}")
        progress(f"  {self.kind} chain ready: {', '.join(names)}")

    def finish(self) -> dict:
        """Stop the injector (its log of sent frames), then the recorder (its recording), then the rest."""
        out: dict = {}
        try:
            out = self.call("finish", timeout_s=20.0)
        except ChainError as err:
            out = {"error": str(err)}
        self.group.wait("fault_injector", 10.0)
        for name in list(self.paused):
            self.resume(name)
        rec = self.group.get("fault_recorder")
        if rec.alive():
            os.kill(rec.pid, signal.SIGINT)
            self.group.wait("fault_recorder", 60.0)
        self.group.stop_all()
        return out

    def stop(self) -> None:
        if self.group is not None:
            for name in list(self.paused):
                self.resume(name)
            self.group.stop_all()

    # ------------------------------------------------------------------ the injector
    def call(self, op: str, timeout_s: float = 60.0, **args) -> dict:
        """Run one injector command and wait for its result (checking for crashes meanwhile)."""
        self._seq += 1
        path = self.command_dir / f"cmd_{self._seq:04d}.json"
        tmp = path.with_suffix(".part")
        tmp.write_text(json.dumps({"op": op, "args": args}))
        tmp.rename(path)
        res = self.command_dir / f"res_{self._seq:04d}.json"
        deadline = time.monotonic() + timeout_s
        while not res.exists():
            self.poll_crashes()
            if not self.group.alive("fault_injector"):
                raise ChainError(f"the injector exited during {op!r}:\n{self.group.get('fault_injector').tail(15)}")
            if time.monotonic() > deadline:
                raise ChainError(f"the injector did not finish {op!r} within {timeout_s:g} s")
            time.sleep(0.01)
        out = json.loads(res.read_text())
        if not out.get("ok"):
            raise ChainError(f"injector {op!r}: {out.get('error')}")
        return out

    def sleep(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.poll_crashes()
            time.sleep(min(0.02, max(0.0, end - time.monotonic())))

    # ------------------------------------------------------------------ processes
    def _event(self, what: str, name: str) -> int:
        t = time.time_ns()
        self.events.append((t, what, name))
        return t

    def poll_crashes(self) -> list[str]:
        """Node processes that exited without the bench stopping them (each noted once)."""
        gone = []
        for name in [*self.nodes, "fault_recorder"]:
            if name in self.expected_down or self.group.alive(name):
                continue
            self.expected_down.add(name)
            code = self.group.get(name).returncode
            self.crashed.append((self._event("crash", name), name, code))
            gone.append(name)
        return gone

    def kill(self, name: str) -> int:
        """kill -9 `name`; its time [ns]."""
        self.expected_down.add(name)
        child = self.group.get(name)
        t = self._event("kill", name)
        os.kill(child.pid, signal.SIGKILL)
        child.popen.wait(timeout=5.0)
        self.paused.discard(name)
        return t

    def restart(self, name: str, progress=print) -> int:
        """Start `name` again (same command) and wait until it is ready; the ready time [ns]."""
        child = self.group.get(name)
        if child.alive():
            self.kill(name)
        since = len(child.log())
        self.group.start(name, child.argv, env=child.env)
        self._event("restart", name)
        self._wait_ready([name], progress, since={name: since})
        self.expected_down.discard(name)
        return self._event("ready", name)

    def pause(self, name: str) -> int:
        os.kill(self.group.get(name).pid, signal.SIGSTOP)
        self.paused.add(name)
        return self._event("sigstop", name)

    def resume(self, name: str) -> int:
        if name in self.paused:
            os.kill(self.group.get(name).pid, signal.SIGCONT)
            self.paused.discard(name)
        return self._event("sigcont", name)

    def pids(self) -> dict[str, int]:
        return {n: self.group.get(n).pid for n in self.nodes if self.group.alive(n)}

    def restore(self, progress=print) -> list[str]:
        """After a row: continue paused nodes, restart dead ones; the names restarted."""
        for name in list(self.paused):
            self.resume(name)
        self.poll_crashes()
        if not self.group.alive("fault_recorder"):
            tail = self.group.get("fault_recorder").tail(15)
            raise ChainError(f"the recorder exited (the recording is lost):\n{tail}")
        restarted = []
        for name in self.nodes:
            if not self.group.alive(name):
                self.restart(name, progress)
                restarted.append(name)
        return restarted
