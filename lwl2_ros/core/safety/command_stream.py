"""Joint commands at the control rate from a stream of target poses: velocity and acceleration limits,
and every command checked before it leaves (limits, capsules, exact geometry) together with the motion from
the last command (`SweptChecker`: the straight segment between them certified capsule-free). An unsafe or
invalid step is never emitted: the stream holds the last safe command and says why (a hold, like a joint
limit, stops at once, whatever the acceleration limit). When the fast verdict refuses a step and the full
report finds no reason, the two disagree: the step is held too (fail closed), as a `disagreement`.

The Python code of this module is the reference the tests compare the native extension with (`native.py`);
production runs the native path, and `LWL2_NATIVE=0` selects this one explicitly (reported as `verdict_path`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.core.native import native_limiter
from lwl2_ros.core.safety.feasibility import FeasibilityChecker
from lwl2_ros.core.safety.limits import STEP_TOLERANCE
from lwl2_ros.core.safety.refusal import Refusal, refusal_kind
from lwl2_ros.core.safety.swept import SweptChecker, SweptResult

DEFAULT_ACCELERATION = 40.0  # rad/s², every joint


@dataclass(frozen=True)
class Command:
    """One emitted command."""

    q: np.ndarray  # (n,) position
    v: np.ndarray  # (n,) velocity [rad/s]
    held: bool  # True when the step was refused and the last safe command is repeated
    reason: str = ""
    kind: Refusal | None = None  # why a step was held (the `kind` on /diagnostics); None when not held


class CommandLimiter:
    """Moves towards the latest target by at most the velocity and acceleration limits per period.

    Args:
        checker: feasibility check applied to every command (`check=False` turns it off: only for scoring
            baselines that have no safety layer, never for commands sent to a robot).
        period_s: control period (default: the robot's).
        velocity_scale: fraction of the URDF velocity limits to use.
        acceleration: acceleration limit [rad/s²] for every joint.
        q0: the current robot pose to start from (the ramp begins there).
        swept: the certificate of each step's motion (default: a `SweptChecker` of `checker`; pass one to share
            it between limiters of the same checker).
    """

    clearance: float | None
    """Capsule clearance of `q` [m], when known (set by `step`; None after `q` is set)."""

    def __init__(self, checker: FeasibilityChecker, q0: np.ndarray, period_s: float | None = None,
                 velocity_scale: float = 1.0, acceleration: float = DEFAULT_ACCELERATION, check: bool = True,
                 swept: SweptChecker | None = None):
        kin = checker.kin
        self.checker = checker
        self.check = check
        self.period = kin.spec.control_period_s if period_s is None else float(period_s)
        if not 0 < self.period < 1:
            raise ConfigError(f"control period must be in (0, 1) s, got {self.period}")
        if not 0 < velocity_scale <= 1:
            raise ConfigError(f"velocity_scale must be in (0, 1], got {velocity_scale}")
        if acceleration <= 0:
            raise ConfigError(f"acceleration must be > 0 rad/s², got {acceleration}")
        self.vmax = kin.velocity_limit * velocity_scale  # (n,)
        self.amax = float(acceleration)
        self._alpha = self.amax / float(np.max(self.vmax))  # line acceleration keeping every joint within amax
        self._lower, self._upper = kin.lower, kin.upper
        self.q = kin.check_pose(q0, "start pose")
        self.v = np.zeros(kin.n)
        self.velocity_scale = velocity_scale
        self.swept = SweptChecker(checker) if swept is None else swept
        if self.swept.checker is not checker:
            raise ConfigError("the limiter's swept check must be built on the limiter's own checker")
        # the motion, its fast check and its swept check in one native call when the checker runs natively (the
        # same steps)
        self._native = (native_limiter(checker.native, self.vmax, self.amax, self.swept._native)
                        if checker.native is not None else None)

    def step(self, target: np.ndarray, dt: float | None = None) -> Command:
        """The next command towards `target` (a feasible pose), `dt` seconds after the last one (default and
        at most one control period: a command sent early, e.g. on a new target, moves less)."""
        dt = self.period if dt is None else min(max(float(dt), 1e-6), self.period)
        target = np.asarray(target, dtype=float)
        if target.shape != self.q.shape or not np.isfinite(target).all():
            self.v = np.zeros_like(self.v)
            return Command(self.q.copy(), self.v.copy(), True, "target is not a finite pose of the right size",
                           Refusal.MALFORMED)
        if self._native is not None:
            d_prev = math.nan if self.clearance is None else self.clearance
            q_next, v_next, within, clearance, swept = self._native.step(self.q, self.v, target, dt,
                                                                         self.checker.capsules.margin, self.check,
                                                                         d_prev)
            if not self.check:
                self.v, self.q = v_next, q_next
                return Command(self.q.copy(), self.v.copy(), False)
            if clearance is None:
                return self._refused(q_next, dt)
            # (the native step's own swept check when the limiter has the native one)
            res = self.swept.result_of(swept) if swept is not None else self.swept.certify(self.q, q_next,
                                                                                           self.clearance, clearance)
            return self._take(q_next, v_next, clearance, res)
        # (ndarray methods and ufuncs, not np.clip/np.max: this runs for every command on small arrays)
        error = target - self.q
        # move along the straight line to the target: `reach` is the time to get there at full speed,
        # `direction` the joint velocities at full speed (the slowest-to-arrive joint at its limit)
        reach = float((np.abs(error) / self.vmax).max())
        if reach < 1e-12:
            v_des = np.zeros_like(error)
        else:
            # fraction of full speed: at most the speed from which the line acceleration stops the motion
            # within `reach` in whole control steps (the discrete form of sqrt(2·α·reach), which arrives too
            # fast by about half a step's deceleration)
            ad = self._alpha * dt
            brake = ad * (math.sqrt(0.25 + 2.0 * reach / (ad * dt)) - 0.5)
            speed = min(1.0, reach / dt, brake)
            v_des = (speed / reach) * error
        # the velocity changes towards v_des by at most amax·dt on every joint, all joints scaled alike: from rest
        # (and whenever v is along the line) the command stays on the straight line the planner checked
        dv = self.amax * dt
        change = v_des - self.v
        largest = float(np.abs(change).max())
        v = self.v + (change * (dv / largest) if largest > dv else change)
        over = float((np.abs(v) / self.vmax).max())
        if over > 1.0:
            v = v / over
        step = v * dt
        # a joint that would pass its target lands on it when that is within the acceleration limit; else it
        # brakes as the limit allows and comes back (a moving target, or braking from an earlier direction:
        # stopping it dead at the target took up to ~20× the acceleration limit in 6–11% of the commands)
        land = (np.abs(step) > np.abs(error)) & (np.abs(error / dt - self.v) <= dv + 1e-12)
        step = np.where(land, error, step)
        q_next = np.minimum(np.maximum(self.q + step, self._lower), self._upper)  # (a joint limit stops dead)
        step = q_next - self.q
        if not self.check:
            self.v, self.q = step / dt, q_next
            return Command(self.q.copy(), self.v.copy(), False)
        within = bool((np.abs(step) <= self.vmax * dt + STEP_TOLERANCE).all())
        clearance = self.checker.feasible_clearance(q_next) if within else None
        if clearance is None:  # the full report only to say why
            return self._refused(q_next, dt)
        return self._take(q_next, step / dt, clearance, self.swept.certify(self.q, q_next, self.clearance, clearance))

    def _take(self, q_next: np.ndarray, v_next: np.ndarray, clearance: float, swept: SweptResult) -> Command:
        """A step the fast check passed: taken when its motion from the last command is certified, else held."""
        why = self.swept.reason(swept)  # None when the motion is certified
        if why is not None:
            self.v = np.zeros_like(self.v)
            return Command(self.q.copy(), self.v.copy(), True, why, Refusal.SWEPT)
        self.v, self.q, self.clearance = v_next, q_next, clearance
        return Command(self.q.copy(), self.v.copy(), False)

    def _refused(self, q_next: np.ndarray, dt: float) -> Command:
        """The full report of a step the fast check refused: hold and say why. A report that finds no reason
        disagrees with the fast verdict: the step is held all the same (fail closed), as a `disagreement`."""
        report = self.checker.check(q_next, self.q, dt, self.velocity_scale)
        self.v = np.zeros_like(self.v)
        if report.ok:
            return Command(self.q.copy(), self.v.copy(), True, "disagreement: the fast verdict refused the step and "
                           "the full report found no reason: holding", Refusal.DISAGREEMENT)
        return Command(self.q.copy(), self.v.copy(), True, "; ".join(report.reasons[:3]),
                       refusal_kind(report.reasons))

    def stopping_pose(self) -> np.ndarray:
        """(n,) where `step` towards it comes to rest from the current velocity without braking harder than the
        acceleration limit: along the current velocity, far enough that the braking speed of the line
        (`step`: at most alpha·dt·(sqrt(0.25 + 2·reach/(alpha·dt²)) - 0.5) of full speed, reach R in seconds at
        full speed) is no lower than the current speed m (a fraction of full speed): R >= m²/(2·alpha) + m·dt/2,
        one period more for rounding; clipped into the joint limits. The pose itself when at rest."""
        m = float((np.abs(self.v) / self.vmax).max())
        if m < 1e-12:
            return self.q.copy()
        tau = m / (2.0 * self._alpha) + 1.5 * self.period  # seconds at the current velocity: R = m·tau
        return np.minimum(np.maximum(self.q + self.v * tau, self._lower), self._upper)

    @property
    def q(self) -> np.ndarray:
        """(n,) the last command (the pose the stream stands at)."""
        return self._q

    @q.setter
    def q(self, value: np.ndarray) -> None:
        self._q = value
        self.clearance = None
