"""Joint commands at the control rate from a stream of target poses: velocity and acceleration limits,
and every command checked before it leaves (limits, capsules, exact geometry). An unsafe or invalid
step is never emitted: the stream holds the last safe command and says why (a hold, like a joint limit,
stops at once, whatever the acceleration limit)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError
from .feasibility import FeasibilityChecker
from .native import native_limiter

DEFAULT_ACCELERATION = 40.0  # rad/s², every joint


@dataclass(frozen=True)
class Command:
    """One emitted command."""

    q: np.ndarray  # (n,) position
    v: np.ndarray  # (n,) velocity [rad/s]
    held: bool  # True when the step was refused and the last safe command is repeated
    reason: str = ""
    kind: str = ""  # of a held step: "disagreement" when the fast check refused it and the full report found no
    # reason (fail closed), else ""


class CommandLimiter:
    """Moves towards the latest target by at most the velocity and acceleration limits per period.

    Args:
        checker: feasibility check applied to every command (`check=False` turns it off: only for scoring
            baselines that have no safety layer, never for commands sent to a robot).
        period_s: control period (default: the robot's).
        velocity_scale: fraction of the URDF velocity limits to use.
        acceleration: acceleration limit [rad/s²] for every joint.
        q0: the current robot pose to start from (the ramp begins there).
    """

    def __init__(self, checker: FeasibilityChecker, q0: np.ndarray, period_s: float | None = None,
                 velocity_scale: float = 1.0, acceleration: float = DEFAULT_ACCELERATION, check: bool = True):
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
        # the motion and its fast check in one native call when the checker runs natively (the same steps)
        self._native = native_limiter(checker.native, self.vmax, self.amax) if checker.native is not None else None

    def step(self, target: np.ndarray, dt: float | None = None) -> Command:
        """The next command towards `target` (a feasible pose), `dt` seconds after the last one (default and
        at most one control period: a command sent early, e.g. on a new target, moves less)."""
        dt = self.period if dt is None else min(max(float(dt), 1e-6), self.period)
        target = np.asarray(target, dtype=float)
        if target.shape != self.q.shape or not np.isfinite(target).all():
            self.v = np.zeros_like(self.v)
            return Command(self.q.copy(), self.v.copy(), True, "target is not a finite pose of the right size")
        if self._native is not None:
            q_next, v_next, within, clearance = self._native.step(self.q, self.v, target, dt,
                                                                  self.checker.capsules.margin, self.check)
            if not self.check or clearance is not None:
                self.v, self.q = v_next, q_next
                if clearance is not None:
                    self.clearance = clearance
                return Command(self.q.copy(), self.v.copy(), False)
            return self._refused(q_next, dt)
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
        dv = self.amax * dt
        v = self.v + np.minimum(np.maximum(v_des - self.v, -dv), dv)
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
        within = bool((np.abs(step) <= self.vmax * dt + 1e-12).all())
        clearance = self.checker.feasible_clearance(q_next) if within else None
        if clearance is not None:  # fast path; the full report only to say why
            self.v, self.q, self.clearance = step / dt, q_next, clearance
            return Command(self.q.copy(), self.v.copy(), False)
        return self._refused(q_next, dt)

    def _refused(self, q_next: np.ndarray, dt: float) -> Command:
        """The full report of a step the fast check refused: hold and say why. When the report finds no reason
        the two verdicts disagree: the step is refused all the same (fail closed), as a `disagreement`."""
        report = self.checker.check(q_next, self.q, dt, self.velocity_scale)
        self.v = np.zeros_like(self.v)
        if not report.ok:
            return Command(self.q.copy(), self.v.copy(), True, "; ".join(report.reasons[:3]))
        return Command(self.q.copy(), self.v.copy(), True, "the verdicts disagree: the fast check refused the step, "
                       "the full report finds no reason (fail closed)", kind="disagreement")

    @property
    def q(self) -> np.ndarray:
        """(n,) the last command (the pose the stream stands at)."""
        return self._q

    @q.setter
    def q(self, value: np.ndarray) -> None:
        self._q = value
        self.clearance = None  # capsule clearance of `q` [m], when known (set by `step`)
