"""core/safety/velocity_gate.py: the rule against every command of the horizon (checked against a brute-force numpy
version of it on random streams), the bound over windows, the cap after a pause, `earliest`, and the Pacer's
order and waits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.safety.limits import STEP_TOLERANCE
from lwl2_ros.core.safety.velocity_gate import GO, REFUSE, WAIT, Pacer, VelocityGate

VMAX = np.array([1.0, 2.0])
PERIOD = 0.008
STEP = VMAX * PERIOD  # (2,) one period at full speed
A = 0.001  # the allowance of these tests


def gate(max_periods: float = 1.0) -> VelocityGate:
    g = VelocityGate(("a", "b"), VMAX, PERIOD, max_periods=max_periods, allowance_s=A)
    g.accept(np.zeros(2), 0.0)
    return g


def brute_force(history: list[tuple[float, np.ndarray]], vmax: np.ndarray, q: np.ndarray, now: float,
                cap: float, horizon: float) -> bool:
    """The rule written out over every command of the horizon, in numpy."""
    times = np.array([t for t, _ in history])
    poses = np.array([p for _, p in history])  # (K, n)
    recent = times >= now - horizon
    within = np.all(np.abs(q - poses[recent]) <= vmax * (now - times[recent] + A)[:, None] + STEP_TOLERANCE)
    return bool(within and np.all(np.abs(q - poses[-1]) <= vmax * cap * PERIOD + STEP_TOLERANCE))


def test_a_stream_at_the_limit_passes_and_a_big_step_never_does():
    g = gate()
    for k in range(1, 20):
        q = k * STEP
        assert g.violations(q, k * PERIOD) == []
        g.accept(q, k * PERIOD)
    never, early = g.split_violations(g.q + 1.5 * STEP, 20 * PERIOD)
    assert never and not early and "in one step" in never[0]
    assert g.split_violations(g.q + 1.5 * STEP, 30 * PERIOD)[0]  # after a pause: still at most max_periods
    assert g.earliest(g.q + 1.5 * STEP, 30 * PERIOD) == math.inf


def test_commands_closer_than_a_period_move_no_faster_than_the_limit():
    """Full-period steps every half period (twice the limit): the second one is early; it passes a period after
    the first, less the allowance. Half steps every half period pass at once."""
    g = gate()
    for k in range(1, 40):
        now, q = k * PERIOD / 2, k * STEP / 2
        assert g.violations(q, now) == [], k
        g.accept(q, now)
    g = gate()
    g.accept(STEP, PERIOD)
    never, early = g.split_violations(2 * STEP, 1.5 * PERIOD)
    assert not never and early and "from the command of" in early[0]
    assert g.earliest(2 * STEP, 1.5 * PERIOD) == pytest.approx(2 * PERIOD - A)
    assert g.violations(2 * STEP, 2 * PERIOD - A - 1e-4) and g.violations(2 * STEP, 2 * PERIOD - A) == []


def test_a_burst_after_a_pause_is_bounded_by_the_time_since_every_earlier_command():
    """A second later, commands 1 ms apart, each a full step from the last: the first passes (the cap), the
    next only a period later: a pause earns nothing beyond `max_periods`."""
    for max_periods in (1.0, 3.0):
        g = gate(max_periods)
        t, q = 1.0, np.zeros(2)
        passed = []
        for k in range(10):
            cand = q + STEP
            if not g.violations(cand, t + k * 0.001):
                g.accept(cand, t + k * 0.001)
                q = cand
                passed.append(k)
        assert passed[0] == 0 and all(b - a >= PERIOD / 0.001 - A / 0.001 - 1e-9 for a, b in zip(passed, passed[1:]))


@pytest.mark.parametrize("max_periods, horizon", [(1.0, 0.2), (2.0, 0.05)])
def test_the_rule_holds_over_every_pair_on_random_streams(rng, max_periods, horizon):
    """Random streams (random spacing 0.1–24 ms, random steps up to 1.5 periods' worth, pauses): the gate's verdict is
    the brute-force rule's; `earliest` is the first time the rule passes; and the accepted stream never moves
    faster than vmax * (D + allowance) over any pair D <= horizon apart, nor faster than vmax * (D + allowance +
    2 allowance D / horizon) over longer ones."""
    vmax = rng.uniform(1.0, 4.0, 13)
    g = VelocityGate(tuple(f"j{i}" for i in range(13)), vmax, PERIOD, max_periods=max_periods, allowance_s=A,
                     horizon_s=horizon)
    t, q = 0.0, np.zeros(13)
    g.accept(q, t)
    history = [(t, q.copy())]
    refused = 0
    for _ in range(1500):
        t += float(rng.choice([0.0001, 0.001, PERIOD / 2, PERIOD, 3 * PERIOD, 0.3]))
        cand = q + rng.uniform(-1.5, 1.5, 13) * vmax * PERIOD * rng.uniform(0.0, 1.0)
        due = g.earliest(cand, t)
        ok = not g.violations(cand, t)
        assert ok == brute_force(history, vmax, cand, t, max_periods, horizon)
        if due < math.inf:
            assert brute_force(history, vmax, cand, max(due, t) + 1e-9, max_periods, horizon)
            if due > t + 1e-6:
                assert not ok and not brute_force(history, vmax, cand, due - 1e-6, max_periods, horizon)
        else:
            assert not ok
        if ok:
            g.accept(cand, t)
            q = cand
            history.append((t, cand.copy()))
        else:
            refused += 1
    assert 100 < refused < 1400
    times = np.array([h[0] for h in history])
    poses = np.array([h[1] for h in history])
    for k in range(len(history)):  # every pair of the accepted stream
        gap = times[k + 1:] - times[k]
        slack = np.where(gap <= horizon, A, A + 2 * A * gap / horizon + A)
        moved = np.abs(poses[k + 1:] - poses[k])
        assert np.all(moved <= vmax * (gap + slack)[:, None] + 1e-6)
    assert g.violations(np.full(13, np.nan), t + PERIOD)  # NaN is never within a limit
    assert "joint values" in g.violations(np.zeros(12), t + PERIOD)[0]  # nor a wrong length
    assert g.earliest(np.full(13, np.nan), t) == math.inf


def test_a_stream_held_back_catches_up_only_slowly_at_the_limit():
    """One command of a stream at the limit is delayed 6 ms on the way: the ones after it are sent as soon as the
    gate passes them, and the lag shrinks by at most one allowance per horizon; at half the limit it is made up
    within two commands."""
    horizon = 0.05
    for fraction in (1.0, 0.5):
        g = VelocityGate(("a", "b"), VMAX, PERIOD, allowance_s=A, horizon_s=horizon)
        g.accept(np.zeros(2), 0.0)
        lags = []
        for k in range(1, 80):
            arrival = k * PERIOD + (0.006 if k == 5 else 0.0)
            t = max(arrival, g.earliest(k * fraction * STEP, arrival))
            g.accept(k * fraction * STEP, t)
            lags.append(t - k * PERIOD)
        after = np.array(lags[5:])
        if fraction == 1.0:
            allowed = 0.006 - A * (1 + np.arange(1, len(after) + 1) * PERIOD / horizon)
            assert np.all(after >= allowed - 1e-9) and after[-1] < 0.006 - A
        else:
            assert np.all(after[1:] <= 1e-9)


def test_reset_starts_a_new_stream_and_bad_settings_are_refused():
    g = gate()
    g.accept(STEP, PERIOD)
    g.reset(np.array([0.5, 0.5]), 10.0)
    assert g.violations(np.array([0.5, 0.5]) + STEP, 10.0 + PERIOD) == []
    g.reset()
    assert g.q is None and g.violations(np.array([9.0, 9.0]), 0.0) == [] and g.earliest(np.zeros(2), 0.0) == -math.inf
    for kwargs in ({"period": 0.0}, {"max_periods": 0.5}, {"allowance_s": -1.0}, {"horizon_s": 0.001}):
        with pytest.raises(ConfigError):
            VelocityGate(("a", "b"), VMAX, **{"period": PERIOD, **kwargs})
    with pytest.raises(ConfigError, match="vmax"):
        VelocityGate(("a", "b"), np.array([1.0, 0.0]), PERIOD)


def test_the_pacer_keeps_order_and_bounds_the_wait():
    g = gate()
    g.accept(STEP, PERIOD)
    pacer = Pacer(g, max_wait_s=0.05)
    t = PERIOD + 0.001
    burst = [(k + 2) * STEP for k in range(4)]  # four full steps at once
    verdicts = [pacer.offer(q, k, t)[0] for k, q in enumerate(burst)]
    assert verdicts == [WAIT] * 4 and len(pacer) == 4
    sent = []
    now = t
    while len(pacer) and now < 1.0:
        verdict, item, reasons, waited = pacer.next(now)
        if verdict == GO:
            g.accept(burst[item], now)
            sent.append((now, item))
            continue
        assert verdict == WAIT, reasons
        now += 0.0005
    assert [k for _, k in sent] == [0, 1, 2, 3]
    for (t1, _), (t2, _) in zip(sent, sent[1:]):
        assert t2 - t1 >= PERIOD - A - 1e-9  # one period apart at the limit, less the one allowance
    assert pacer.next(now) == (WAIT, None, [], 0.0)

    far = pacer.offer(g.q + 1.5 * STEP, "far", now)  # never passes: refused at once
    assert far[0] == REFUSE and "in one step" in far[1][0]
    g.accept(g.q, now)
    late = Pacer(g, max_wait_s=0.002).offer(g.q + STEP, "late", now + 0.001)  # would wait ~6 ms
    assert late[0] == REFUSE and "would wait" in late[1][-1]
    assert Pacer(g, 0.0).offer(g.q + STEP, "x", now + 0.001)[0] == REFUSE
    assert Pacer(g, 0.0).offer(g.q + STEP, "x", now + PERIOD)[0] == GO


def test_a_late_turn_sends_the_newest_waiting_command_that_passes():
    """Quarter steps queued behind one that waits; the turn comes 6 ms late: the newest of those that pass then
    goes out (still within the rule against every earlier command), the ones before it are left out."""
    g = gate()
    g.accept(STEP, PERIOD)
    pacer = Pacer(g, max_wait_s=0.05)
    t = PERIOD + 0.0001
    burst = [STEP + (k + 1) * STEP / 4 for k in range(8)]  # two periods' worth in quarter steps
    history = [(0.0, np.zeros(2)), (PERIOD, STEP.copy())]
    for k, q in enumerate(burst):
        verdict, _ = pacer.offer(q, k, t)
        if verdict == GO:
            g.accept(q, t)
            history.append((t, q))
    first_due = pacer.due(t)
    late = first_due + 0.006
    verdict, item, _, _ = pacer.next(late)
    assert verdict == GO and item > 0 and pacer.skipped == item - (len(history) - 2)
    assert brute_force(history, VMAX, burst[item], late, 1.0, g.horizon)  # what goes out passes the rule
    assert item + 1 >= len(burst) or not brute_force(history, VMAX, burst[item + 1], late, 1.0, g.horizon)
