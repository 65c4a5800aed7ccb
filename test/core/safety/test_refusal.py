"""Refusal codes: every verdict tags its reasons with a `Refusal`; a refusal's kind is read from the codes."""

from __future__ import annotations

import pickle

import numpy as np
from known_poses import ARMS_CROSSED

from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.refusal import DISAGREEMENT, PRIORITY, Reason, Refusal, refusal_kind
from lwl2_ros.core.safety.swept import SweptChecker
from lwl2_ros.core.safety.velocity_gate import REFUSE, Pacer, VelocityGate


def test_the_kind_is_the_first_code_by_priority_whatever_the_texts_say():
    # texts that would mislead a substring test: the code decides
    limit = Reason(Refusal.JOINT_LIMIT, "joint limit: the capsules' neighbour joint")
    speed = Reason(Refusal.VELOCITY, "velocity limit: exact timing")
    assert refusal_kind([speed, limit]) is Refusal.JOINT_LIMIT
    assert refusal_kind([speed]) is Refusal.VELOCITY
    assert refusal_kind([speed, limit, DISAGREEMENT]) is Refusal.DISAGREEMENT
    assert refusal_kind([]) is Refusal.MALFORMED
    assert PRIORITY[0] is Refusal.DISAGREEMENT and set(PRIORITY) == set(Refusal)


def test_a_reason_is_its_text_and_keeps_its_code_through_pickling():
    reason = Reason(Refusal.SWEPT, "swept: capsules a-b")
    assert reason == "swept: capsules a-b" and "; ".join([reason, reason]) == "swept: capsules a-b; swept: capsules a-b"
    back = pickle.loads(pickle.dumps(reason))
    assert back == reason and back.code is Refusal.SWEPT
    assert Refusal.COLLISION == "collision"  # the /diagnostics kind text


def test_every_verdict_tags_its_reasons(models):
    kin, caps, exact = models("theo")
    feas = FeasibilityChecker(kin, caps, exact, second_opinion=True)
    crossed = np.array(ARMS_CROSSED["theo"])
    assert Refusal.COLLISION in {r.code for r in feas.check(crossed).reasons}
    out = kin.neutral()
    out[1] = 3.0
    assert Refusal.JOINT_LIMIT in {r.code for r in feas.check(out).reasons}
    fast = kin.neutral()
    fast[0] = 0.5
    assert [r.code for r in feas.check(fast, kin.neutral(), 0.008).reasons] == [Refusal.VELOCITY]
    assert feas.check(np.full(kin.n, np.nan)).reasons[0].code is Refusal.MALFORMED

    swept = SweptChecker(feas)
    why = swept.why(kin.neutral(), crossed)
    assert why is not None and why.code is Refusal.SWEPT

    gate = VelocityGate(kin.joint_names, kin.velocity_limit, 0.008)
    gate.accept(kin.neutral(), 0.0)
    verdict, reasons = Pacer(gate, 0.0).offer(fast, None, 0.001)
    assert verdict == REFUSE and reasons and {r.code for r in reasons} == {Refusal.VELOCITY}
