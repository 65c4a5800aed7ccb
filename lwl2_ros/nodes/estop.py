"""The e-stop latch of every node that moves the robot (transition_planner, collision_guard, robot_driver,
pybullet_sim): one rule, however the e-stop is sent.

The names are relative (`topics.py`): in namespace `/theo_a` the node listens to `/theo_a/lwl2/estop` and so on;
in the root namespace they are `/lwl2/estop`, `/lwl2/rearm`, `/lwl2/estop_state`. Messages and reports name the
resolved topics.

Stopping:
- `lwl2/estop` (std_msgs/Bool, this robot's) or `/lwl2/estop_all` (global: every node of every namespace) `true`,
  from a publisher of any QoS: each is subscribed twice, reliable+volatile and best_effort+volatile (depth 10).
  A volatile reader matches volatile and transient-local writers, a best-effort reader matches best-effort
  writers, so `ros2 topic pub`, a latched publisher and a best-effort one all reach it. `true` latches and marks
  that topic's e-stop *asserted*; `false` only marks it released. The two are independent: either latches.
- the service `~/estop` (std_srvs/srv/Trigger, e.g. `/collision_guard/estop`): latches like the topic.
- `lwl2/estop_state` `true` from another node of the namespace: every latch publishes its state there
  (std_msgs/Bool, reliable, transient local, depth 1) at start and on every change and listens to it, so a node
  started after an e-stop (either one) latches too. `false` there never clears a latch. (A chain started in
  another namespace after a global e-stop has no such state to latch on: send `/lwl2/estop_all` again, as
  `ros2 topic pub` does every second.)

Restarting, only by an explicit re-arm, per namespace (there is no global re-arm): `lwl2/rearm` (std_msgs/Empty,
subscribed the same two ways) or the service `~/rearm` (Trigger), which re-arms this node and publishes
`lwl2/rearm` so the others of its namespace re-arm too. A re-arm is refused, with the reason, while an e-stop is
asserted (the last `lwl2/estop` or the last `/lwl2/estop_all` was `true`).
Release alone never restarts motion, and after a re-arm each node waits for new input.

A reliable writer reaches both subscriptions: each message is then handled twice, which changes nothing
(latching, releasing and re-arming are idempotent). The node's own states come back on its state subscription;
it counts them out (a value it published and has not seen back yet is taken for its own), so a re-arm right
after an e-stop is not undone by the node's own `true` still on its way. Another node's `true` still on its way
at a re-arm closes the latch again: the safe side; re-arm again. (The C++ EventsExecutor of the node
processes cannot hand message info to Python callbacks, so messages are not told apart by writer.)
The node's hook `on_change(latched)` runs first, then the state is published, logged and reported on
`/diagnostics` (kind `estop` when latched, `rearm` when a re-arm is refused).
"""

from __future__ import annotations

from collections.abc import Callable

from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Bool, Empty
from std_srvs.srv import Trigger

from .diagnostics import OK, WARN, Reporter
from .topics import ESTOP, ESTOP_ALL, ESTOP_STATE, LATCHED_QOS, REARM

COMMAND_QOS = (
    QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.RELIABLE,
               durability=DurabilityPolicy.VOLATILE),
    QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10, reliability=ReliabilityPolicy.BEST_EFFORT,
               durability=DurabilityPolicy.VOLATILE),
)
"""The two subscriptions of each e-stop topic and of the re-arm: together they match a writer of any QoS."""
STATE_QOS = LATCHED_QOS
"""`lwl2/estop_state` writers: reliable, transient local, depth 1 (each node's latest state)."""
STATE_READER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=16, reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.TRANSIENT_LOCAL)
"""`lwl2/estop_state` reader: room for the latest state of every node that a late joiner receives at once."""


class EstopLatch:
    """One node's e-stop latch: subscriptions, services, the shared state topic, reports.

    `on_change(True)` runs when the latch closes (the node stops at once), `on_change(False)` after a re-arm
    (the node waits for new input). `latched`: the latch; `asserted`: the last message on either e-stop topic
    was true (`asserted_on` says which: resolved names).
    """

    def __init__(self, node: Node, report: Reporter, on_change: Callable[[bool], None]):
        self.node, self.report, self.on_change = node, report, on_change
        self.latched = False
        self.estop_topic, self.estop_all_topic = node.resolve_topic_name(ESTOP), node.resolve_topic_name(ESTOP_ALL)
        self.rearm_topic, self.state_topic = node.resolve_topic_name(REARM), node.resolve_topic_name(ESTOP_STATE)
        self._asserted = {self.estop_topic: False, self.estop_all_topic: False}
        self.why = ""  # what latched it last
        self.latches = self.rearms = self.refused = 0
        self._echoes: list[bool] = []  # states this node published that have not come back to it yet
        self.state_pub = node.create_publisher(Bool, ESTOP_STATE, STATE_QOS)
        self.rearm_pub = node.create_publisher(Empty, REARM, COMMAND_QOS[0])
        for qos in COMMAND_QOS:
            # the reliable reader does not match best-effort writers; the best-effort reader takes those, so the
            # mismatch is expected: no warning for it
            quiet = (SubscriptionEventCallbacks(incompatible_qos=lambda event: None)
                     if qos.reliability == ReliabilityPolicy.RELIABLE else None)
            for name, topic in ((ESTOP, self.estop_topic), (ESTOP_ALL, self.estop_all_topic)):
                node.create_subscription(Bool, name, self._estop_reader(topic), qos, event_callbacks=quiet)
            node.create_subscription(Empty, REARM, self._on_rearm, qos, event_callbacks=quiet)
        node.create_subscription(Bool, ESTOP_STATE, self._on_state, STATE_READER_QOS)
        node.create_service(Trigger, "~/estop", self._serve_estop)
        node.create_service(Trigger, "~/rearm", self._serve_rearm)
        self._publish_state()

    @property
    def asserted(self) -> bool:
        """The last message on `lwl2/estop` or on `/lwl2/estop_all` was true."""
        return any(self._asserted.values())

    @property
    def asserted_on(self) -> list[str]:
        """The e-stop topics whose last message was true."""
        return [topic for topic, on in self._asserted.items() if on]

    # ------------------------------------------------------------------ the latch
    def latch(self, why: str) -> bool:
        """Close the latch (True when it was open): the node's hook first, then state, log, report."""
        if self.latched:
            return False
        self.latched, self.why = True, why
        self.latches += 1
        self.on_change(True)
        self._publish_state()
        self.node.get_logger().warning(f"e-stop latched ({why}): holding until a re-arm")
        self.report.status(WARN, f"e-stop latched ({why}): holding until a re-arm",
                           {"kind": "estop", "estop": True, "by": why})
        return True

    def rearm(self, why: str) -> tuple[bool, str]:
        """Open the latch unless an e-stop is asserted; (done, what happened)."""
        if self.asserted:
            self.refused += 1
            on = " and ".join(self.asserted_on)
            message = (f"re-arm ({why}) refused: the e-stop is still asserted (the last {on} was true); "
                       f"publish false on {on} first")
            self.report.problem("rearm", message)
            return False, message
        if not self.latched:
            return True, "not latched: nothing to re-arm here"
        self.latched = False
        self.rearms += 1
        self.on_change(False)
        self._publish_state()
        self.node.get_logger().info(f"re-armed ({why}): waiting for new input")
        self.report.status(OK, f"re-armed ({why}): waiting for new input", {"estop": False, "by": why})
        return True, "re-armed: waiting for new input"

    def _publish_state(self) -> None:
        self._echoes = [*self._echoes[1 - STATE_READER_QOS.depth:], self.latched]  # (the reader keeps as many)
        self.state_pub.publish(Bool(data=self.latched))

    # ------------------------------------------------------------------ inputs
    def _estop_reader(self, topic: str) -> Callable[[Bool], None]:
        def on_estop(msg: Bool) -> None:
            self._on_estop(topic, msg)
        return on_estop

    def _on_estop(self, topic: str, msg: Bool) -> None:
        if msg.data:
            self._asserted[topic] = True
            self.latch(f"{topic} true")
        elif self._asserted[topic]:
            self._asserted[topic] = False
            if self.latched:
                still = f"; still asserted on {' and '.join(self.asserted_on)}" if self.asserted else ""
                self.node.get_logger().info(f"e-stop released on {topic}{still}: still holding until a re-arm "
                                            f"({self.rearm_topic} or ~/rearm)")
                self.report.status(WARN, f"e-stop released on {topic}{still}: holding until a re-arm",
                                   {"estop": True})

    def _on_rearm(self, msg: Empty) -> None:
        self.rearm(self.rearm_topic)

    def _on_state(self, msg: Bool) -> None:
        value = bool(msg.data)
        if value in self._echoes:
            self._echoes.remove(value)  # this node's own (or one like it, which it has published itself)
            return
        if not value or self.latched:
            return
        self.latch(f"another node's e-stop on {self.state_topic}")

    def _serve_estop(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        done = self.latch("service ~/estop")
        response.success = True
        response.message = "e-stop latched" if done else f"already latched ({self.why})"
        return response

    def _serve_rearm(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        done, message = self.rearm("service ~/rearm")
        if done:
            self.rearm_pub.publish(Empty())
            message += f"; {self.rearm_topic} sent to the other nodes"
        response.success, response.message = done, message
        return response
