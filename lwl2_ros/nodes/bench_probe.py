"""bench_probe: the source and sink of `lwl2 bench pipeline`.

Publishes PoseArray skeletons of a clip on `output` at `rate` Hz, each with a unique, increasing header
stamp (the wall-clock send time), plus the latched skeleton info; records the receive time of the first
message on `input` that carries each stamp. Phases: warm-up (publish until the first reply comes back,
then `settle_s` more; at most `warmup_timeout_s`), measurement (`seconds` × `rate` frames), drain
(`drain_s` for the last replies). Then it writes its record to `result_file` and exits: the stamps it sent, the
first arrival of each stamp on `input` and on each tap, and how late each send was; `lwl2 bench pipeline` matches
them and makes the percentiles (`cli/bench_pipeline.probe_summary`).

With `robot` set it is also an ideal driver: it publishes `/joint_states` at `states_hz`, the robot's
neutral pose until the first command and the last received command after, so a planner that starts from
the current joint states has one.

The probe costs the same in every phase and as little as it can: the skeletons are serialized once and
only their stamp bytes change; replies are taken raw and only their stamp is read (`cdr.read_stamp`).
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path

from geometry_msgs.msg import PoseArray
from rclpy.node import Node
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from lwl2_ros.core.robot.skeleton import KEYPOINTS

from .cdr import little_endian, read_stamp_ns, write_stamp_ns
from .errors import NodeConfigError
from .messages import pose_array, steady_clock, to_stamp
from .params import Param, Params
from .relay import message_class
from .spin import run_nodes
from .topics import COMMANDS, LATCHED_QOS, PIPELINE_QOS, PLANNED_QOS, SKELETON, STATES, STREAM_QOS


class BenchProbe(Node):
    """Timed skeleton source and first-arrival sink."""

    def __init__(self, **kwargs):
        super().__init__("bench_probe", **kwargs)
        self.params = Params(self, [
            Param("rate", 240.0, "skeleton publish rate [Hz]", low=1.0, high=5000.0, read_only=True),
            Param("seconds", 10.0, "measurement length [s]", low=0.05, high=3600.0, read_only=True),
            Param("warmup_timeout_s", 30.0, "give up when no reply came back after this long [s]", low=0.1,
                  high=600.0, read_only=True),
            Param("settle_s", 1.0, "keep warming up this long after the first reply [s]", low=0.0, high=60.0,
                  read_only=True),
            Param("drain_s", 1.0, "wait this long for the last replies [s]", low=0.0, high=60.0, read_only=True),
            Param("clip", "humanoid3d_punch", "DeepMimic clip name, BVH or clip file of the skeletons",
                  read_only=True),
            Param("output", SKELETON, "PoseArray topic to publish", read_only=True),
            Param("input", COMMANDS, "topic whose header stamps are matched", read_only=True),
            Param("input_type", "sensor_msgs/msg/JointState", "message type of `input`", read_only=True),
            Param("result_file", "", "where to write the result JSON (required)", read_only=True),
            Param("taps", [], "intermediate topics whose first arrival per stamp is timed too", kind="string_array",
                  read_only=True),
            Param("taps_type", "sensor_msgs/msg/JointState", "message type of the `taps`", read_only=True),
            Param("robot", "", "also act as an ideal driver of this robot on /joint_states ('' = no)",
                  read_only=True),
            Param("states_subscribers", 2, "ideal driver: before the first skeleton, wait until this many nodes "
                  "subscribe /joint_states (the planner and the guard must both start from the same pose)", low=0,
                  high=64, read_only=True),
            Param("states_hz", 100.0, "rate of the ideal driver's /joint_states [Hz]", low=1.0, high=1000.0,
                  read_only=True),
        ])
        p = self.params
        if not p["result_file"]:
            raise NodeConfigError("bench_probe: parameter result_file is required")
        from lwl2_ros.io.bags import skeleton_info

        from .mocap_player import clip_skeleton

        skel = clip_skeleton(p["clip"], list(KEYPOINTS), include_hips=True)
        # one serialized PoseArray per clip frame; the stamp is bytes 4..12 (after the encapsulation header)
        self.frames = [bytearray(serialize_message(pose_array(pts, to_stamp(0)))) for pts in skel.positions]
        if not all(little_endian(f) for f in self.frames):
            raise NodeConfigError("bench_probe: rclpy serialised the skeletons big-endian; the stamp patch needs "
                                  "little-endian CDR")
        self.pub = self.create_publisher(PoseArray, p["output"], PIPELINE_QOS)
        info = self.create_publisher(String, p["output"] + "_info", LATCHED_QOS)
        info.publish(String(data=json.dumps(skeleton_info(skel, p["output"]))))
        self._info_pub = info
        self.create_subscription(message_class(p["input_type"]), p["input"], self._on_reply, STREAM_QOS, raw=True)
        self.first_reply: dict[int, int] = {}  # stamp [ns] → first receive time [ns]
        self.first_tap: dict[str, dict[int, int]] = {t: {} for t in p["taps"]}
        for topic in p["taps"]:
            self.create_subscription(message_class(p["taps_type"]), topic, self._tap(self.first_tap[topic]),
                                     PLANNED_QOS, raw=True)
        self.replies = 0
        self.diagnostics: dict[str, dict[str, str]] = {}  # status name → the values of its last report
        from diagnostic_msgs.msg import DiagnosticArray

        from .topics import DIAG_QOS, DIAGNOSTICS

        self.create_subscription(DiagnosticArray, DIAGNOSTICS, self._on_diagnostics, DIAG_QOS)
        self.measured: list[int] = []  # stamps of the measured frames
        self.send_late_ms: list[float] = []  # how late each measured frame left, against its schedule
        self.result: dict | None = None
        self.done = threading.Event()
        self._stop = threading.Event()
        self._last_ns = 0
        self._measuring = False
        self._last_cmd: bytearray | None = None  # the last reply (a serialized JointState command)
        self._states_type = message_class(p["input_type"]) is JointState
        if p["robot"]:
            from lwl2_ros.core.robot.kinematics import RobotKinematics

            kin = RobotKinematics(p["robot"])
            self._names, self._neutral = list(kin.joint_names), [float(x) for x in kin.neutral()]
            self.states_pub = self.create_publisher(JointState, STATES, STREAM_QOS)
            self.create_timer(1.0 / p["states_hz"], self._publish_states, clock=steady_clock())
        self._thread = threading.Thread(target=self._run, name="bench_probe", daemon=True)
        self._thread.start()

    # ------------------------------------------------------------------ sink
    def _on_reply(self, raw: bytes) -> None:
        now = time.time_ns()
        self.replies += 1
        ns = read_stamp_ns(raw)
        if ns not in self.first_reply:
            self.first_reply[ns] = now
        if self._states_type and little_endian(raw):  # the stamp is patched in place
            self._last_cmd = bytearray(raw)

    def _on_diagnostics(self, msg) -> None:
        if self._measuring:
            for st in msg.status:
                self.diagnostics[st.name] = {"message": st.message, **{kv.key: kv.value for kv in st.values}}

    @staticmethod
    def _tap(first: dict[int, int]):
        def on_msg(raw: bytes) -> None:
            first.setdefault(read_stamp_ns(raw), time.time_ns())
        return on_msg

    def _publish_states(self) -> None:
        last, now = self._last_cmd, time.time_ns()
        if last is None:
            msg = JointState(name=self._names, position=self._neutral)
            msg.header.stamp = to_stamp(now)
            self.states_pub.publish(msg)
        else:  # the last command as the robot's state (its positions and velocities), stamped now
            write_stamp_ns(last, now)
            self.states_pub.publish(bytes(last))

    # ------------------------------------------------------------------ source
    def _send(self, i: int) -> int:
        msg = self.frames[i % len(self.frames)]
        ns = max(time.time_ns(), self._last_ns + 1)
        self._last_ns = ns
        write_stamp_ns(msg, ns)
        self.pub.publish(bytes(msg))
        return ns

    def _run(self) -> None:
        try:
            self.result = self._measure()
        except Exception as err:  # report, never hang
            self.result = {"error": f"{type(err).__name__}: {err}"}
        Path(self.params["result_file"]).write_text(json.dumps(self.result))
        self.done.set()

    def _wait_for_state_subscribers(self, deadline: float) -> None:
        p = self.params
        if not p["robot"] or not p["states_subscribers"]:
            return
        while self.states_pub.get_subscription_count() < p["states_subscribers"] and time.monotonic() < deadline:
            if self._stop.wait(0.02):
                return
        self._stop.wait(0.5)  # a few joint states reach every subscriber before anything moves

    def _measure(self) -> dict:
        p = self.params
        period = 1.0 / p["rate"]
        t0 = time.monotonic()
        self._wait_for_state_subscribers(t0 + p["warmup_timeout_s"])
        due, i, first_at = t0, 0, None
        warm_stamps: list[int] = []
        while True:  # warm-up
            if self._stop.is_set():
                return {"error": "stopped during warm-up"}
            warm_stamps.append(self._send(i))
            i += 1
            now = time.monotonic()
            if first_at is None and self.first_reply:
                first_at = now
            if first_at is not None and now - first_at >= p["settle_s"]:
                break
            if first_at is None and now - t0 > p["warmup_timeout_s"]:
                return {"error": f"no message on {p['input']} within {p['warmup_timeout_s']} s", "sent": 0,
                        "received": 0}
            due += period
            time.sleep(max(0.0, due - time.monotonic()))
        warm_got = sum(1 for s in warm_stamps if s in self.first_reply)
        n = max(1, int(round(p["seconds"] * p["rate"])))
        self._measuring = True
        start = time.monotonic()
        due = start
        for k in range(n):
            if self._stop.is_set():
                break
            time.sleep(max(0.0, due - time.monotonic()))
            self.send_late_ms.append((time.monotonic() - due) * 1e3)
            self.measured.append(self._send(i + k))
            due += period
        send_s = time.monotonic() - start
        end = time.monotonic() + p["drain_s"]
        while time.monotonic() < end and not all(s in self.first_reply for s in self.measured[-5:]):
            time.sleep(0.01)
        time.sleep(min(0.05, max(0.0, end - time.monotonic())))
        self._measuring = False
        return {"sent_ns": list(self.measured), "reply_arrivals": list(self.first_reply.items()),  # (stamp, t) [ns]
                "tap_arrivals": {t: list(got.items()) for t, got in self.first_tap.items()},
                "send_late_ms": list(self.send_late_ms), "diagnostics": self.diagnostics, "rate_hz": p["rate"],
                "seconds": p["seconds"], "send_s": send_s, "warmup_s": start - t0, "warmup_sent": len(warm_stamps),
                "warmup_received": warm_got, "replies": self.replies}

    def destroy_node(self):
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        return super().destroy_node()


def main(args: list[str] | None = None) -> None:
    raise SystemExit(run_nodes([BenchProbe], "bench_probe", args, done=lambda nodes: nodes[0].done.is_set(),
                               exit_code=lambda nodes: 0 if nodes and nodes[0].result and "error" not in
                               nodes[0].result else 1))


if __name__ == "__main__":
    main()
