"""The throttle actuator: stepper (paper section 6), its supervisor, and the throttle driver's gate.

:class:`StepperThrottle` holds an integer step count from the plate's closed
stop; each 12 ms sample it moves at most ``max_rate*h`` (10.8 deg, 12 steps)
towards the step nearest the desired angle, or towards the safe angle when not
enabled.

:class:`ActuatorSupervisor` is the actuator's state: disabled, armed (enables
on the next valid sample, starting from the measured plate: bumpless),
enabled, held (a stale input: plate to the safe angle, resumes bumpless on
the next valid sample) or tripped with a latched reason.  Only an explicit
re-arm clears a trip.

:class:`StepLossMonitor` (a robust addition, off by default) learns the
stepper's pull-out rate from the throttle position sensor: lost steps slow the
stepper down, and nothing it reads can move the plate.

:class:`ThrottleDriver` is the receiving end of ``throttle/command`` (the plant
simulator stands for the throttle body's driver): it accepts a command only
when its stamp is within ``[now - timeout, now + tolerance]``, newer than the
last one taken, finite, inside the plate's stops and reachable from the last
applied command at the stepper's rate; with no valid command for the timeout,
or with more than one publisher on the topic, it springs the plate closed.
"""

from __future__ import annotations

import math

from . import ops
from .schemas import SAMPLE_PERIOD_S


class StepperThrottle:
    """Rate-limited, quantised throttle plate command (both backends).

    Parameters
    ----------
    step : float, rad; one motor step (0.9 deg)
    max_rate : float, rad/s (900 deg/s)
    sample_period : float, s
    angle_range : (float, float), rad; plate stops
    safe_angle : float, rad; where the plate goes on a fault (closed / idle)
    n : None (one engine) or number of draws
    """

    def __init__(
        self,
        *,
        step=math.radians(0.9),
        max_rate=math.radians(900.0),
        sample_period=SAMPLE_PERIOD_S,
        angle_range=(math.radians(0.926), math.radians(79.56)),
        safe_angle=None,
        n=None,
    ):
        self.xp = ops.backend(n)
        self.step = float(step)
        self.sample_period = float(sample_period)
        self.min_angle, self.max_angle = (float(a) for a in angle_range)
        if not self.max_angle > self.min_angle:
            raise ValueError("stepper angle range must be increasing")
        self.max_steps = int(math.floor((self.max_angle - self.min_angle) / self.step + 1e-9))
        self.steps_per_sample = max(1, int(math.floor(max_rate * sample_period / self.step + 1e-9)))
        safe = self.min_angle if safe_angle is None else float(safe_angle)
        self.safe_steps = self.xp.quantize((safe - self.min_angle) / self.step, self.max_steps)
        self.position = self.xp.full(0.0) * 0 + self.safe_steps

    def to_steps(self, angle):
        """Nearest step count of ``angle`` [rad] inside the stops (NaN: the closed stop)."""
        return self.xp.quantize((angle - self.min_angle) / self.step, self.max_steps)

    @property
    def angle(self):
        """Commanded plate angle [rad]."""
        return self.min_angle + self.position * self.step

    @property
    def safe_angle(self) -> float:
        """The safe plate angle [rad], on the step grid."""
        return self.min_angle + self.safe_steps * self.step

    @property
    def max_move(self) -> float:
        """Largest move in one sample [rad] (10.8 deg at 900 deg/s and 12 ms)."""
        return self.steps_per_sample * self.step

    def reset(self, angle=None):
        """Place the stepper at ``angle`` (the safe position if None) at once."""
        target = self.safe_steps if angle is None else self.to_steps(angle)
        self.position = self.xp.full(0.0) * 0 + target

    def update(self, angle_des, enabled=True):
        """Move towards ``angle_des`` (the safe angle if not enabled or not finite) [rad]."""
        xp = self.xp
        target = xp.where(
            xp.isfinite(angle_des) & enabled, self.to_steps(angle_des), self.safe_steps
        )
        move = xp.clip(target - self.position, -self.steps_per_sample, self.steps_per_sample)
        self.position = self.position + move
        return self.angle


class StepLossMonitor:
    """The stepper's pull-out rate, learned from the throttle position sensor (one engine).

    An open-loop stepper asked to slew faster than its pull-out rate loses steps: the plate
    then sits off the step count, and nothing in the count says so (the paper's stepper is
    open loop).  Each sample the monitor reads the gap between the step count and the plate
    the sensor reports, but only once the count has held one value for two samples: a plate
    on its way, or a command a sample late in real time, gives no reading.  When the gap has
    moved by ``tolerance`` or more since the last reading, steps were lost, and the moves it
    lets the controller ask for come down one step a sample, to no less than ``min_rate``.  A
    reading with the count at a stop only takes the new gap (the driver re-homes the count
    there).

    The monitor never moves the plate: a wrong or hostile position reading can only make the
    controller's moves slower, never open the throttle, and the way to the safe angle keeps
    the stepper's full rate (the closed stop re-homes whatever steps that loses).  The steps
    already lost stay lost; the adaptation's MAX estimate takes them up, and the closed stop
    re-homes them.

    Parameters
    ----------
    stepper : StepperThrottle (one engine)
    tolerance : float, rad; 0 turns the monitor off
    min_rate : float, rad/s; the slowest it takes the controller's moves
    """

    def __init__(self, stepper: StepperThrottle, tolerance: float, min_rate: float):
        self.stepper = stepper
        self.tolerance = float(tolerance)
        self.max_steps = stepper.steps_per_sample
        self.min_steps = min(
            self.max_steps,
            max(1, int(math.floor(min_rate * stepper.sample_period / stepper.step + 1e-9))),
        )
        self.steps = self.max_steps  # the controller's largest move a sample, in steps
        self.losses = 0
        self.reset()

    @property
    def enabled(self) -> bool:
        """The monitor is on (a tolerance above 0)."""
        return self.tolerance > 0.0

    @property
    def rate(self) -> float:
        """The controller's moves' rate now [rad/s]."""
        return self.steps * self.stepper.step / self.stepper.sample_period

    @property
    def max_rate(self) -> float:
        """The stepper's rate as configured [rad/s]."""
        return self.max_steps * self.stepper.step / self.stepper.sample_period

    def reset(self):
        """Forget the readings (the actuator enabled again, or went to the safe angle)."""
        self.held = []  # the last two commands [rad]
        self.gap = None

    def observe(self, plate_meas: float) -> bool:
        """Read the plate before this sample's move; True if it slowed the moves."""
        if not self.enabled or len(self.held) < 2 or not math.isfinite(plate_meas):
            return False
        count, before = self.held
        if count != before:
            return False
        gap = count - plate_meas
        s = self.stepper
        at_stop = count <= s.min_angle + 1e-9 or count >= s.min_angle + s.max_steps * s.step - 1e-9
        if self.gap is None or at_stop:
            self.gap = gap
            return False
        if abs(gap - self.gap) < self.tolerance:
            return False
        self.gap = gap
        self.losses += 1
        if self.steps <= self.min_steps:
            return False
        self.steps -= 1
        return True

    def limit(self, angle_des: float) -> float:
        """The controller's target [rad], no more than the learned move from the count."""
        if self.steps >= self.max_steps or not math.isfinite(angle_des):
            return angle_des
        reach = (self.steps + 0.25) * self.stepper.step  # rounds to ``steps`` steps
        angle = self.stepper.angle
        return min(max(angle_des, angle - reach), angle + reach)

    def record(self, command: float):
        """The command this sample sent [rad] (kept only when the monitor is on)."""
        if self.enabled:
            self.held = [float(command), *self.held[:1]]


#: States of the actuator supervisor.
DISABLED, ARMED, ENABLED, HELD, TRIPPED = "disabled", "armed", "enabled", "held", "tripped"


class ActuatorSupervisor:
    """Enable, trip latch and re-arm of the throttle actuator (the plate's owner).

    ``arm()`` asks for the next valid sample to enable the actuator;
    ``disarm()`` disables it (plate to the safe angle); ``hold(reason)``
    drives the plate to the safe angle until the next valid sample, which
    enables it again (an input that went quiet for a moment); ``trip(reason)``
    latches a fault that only ``arm()`` (an explicit re-arm) clears.  Each
    sample, :meth:`sample` says whether the actuator tracks the controller
    (True) or drives the plate to the safe angle (False), and whether this
    sample enabled it (the stepper then starts from the measured plate).
    """

    def __init__(self):
        self.state = DISABLED
        self.reason = "not armed"
        self.trips = 0
        self.holds = 0

    @property
    def enabled(self) -> bool:
        """The actuator tracks the controller's demand."""
        return self.state == ENABLED

    def arm(self) -> str:
        """Enable on the next valid sample; clears a latched trip (logged by the caller)."""
        previous = self.reason if self.state == TRIPPED else None
        self.state = ARMED
        self.reason = "armed: enables on the next valid sample"
        return previous

    def disarm(self, reason="disabled"):
        """Disable: the plate goes to the safe angle."""
        if self.state != TRIPPED:
            self.state = DISABLED
            self.reason = reason

    def hold(self, reason: str) -> bool:
        """Plate to the safe angle until the next valid sample; True if this call held it."""
        if self.state not in (ENABLED, ARMED):
            return False
        self.state = HELD
        self.reason = reason
        self.holds += 1
        return True

    def trip(self, reason: str) -> bool:
        """Latch a fault (the first reason stays); True if this call tripped it."""
        if self.state == TRIPPED:
            return False
        was_tracking = self.state in (ENABLED, ARMED, HELD)
        self.state = TRIPPED
        self.reason = reason
        self.trips += was_tracking
        return True

    def sample(self, valid: bool) -> tuple[bool, bool]:
        """(tracking, just_enabled) for a sample whose inputs are ``valid``."""
        if not valid:
            if self.state in (ENABLED, ARMED, HELD):
                self.trip("non-finite or out-of-range input")
            return False, False
        if self.state in (ARMED, HELD):
            self.state = ENABLED
            self.reason = "enabled"
            return True, True
        return self.state == ENABLED, False


class ThrottleDriver:
    """The throttle body's end of ``throttle/command``: which command the plate follows.

    Parameters
    ----------
    closed : float, rad; the closed stop (the return spring's position)
    plate_range : (float, float), rad; commands outside are invalid
    max_move : float, rad; largest move of the stepper in one period
    period_ns : int; the sample period
    timeout_ns : int; a command stamped longer ago is refused; and the plate springs closed
        within this long of the last valid command's arrival (see :meth:`tick`)
    future_ns : int; how far ahead of the driver's clock a stamp may be
    rate_tolerance : float; a command may differ from the last one taken by
        ``rate_tolerance * max_move`` per period between their stamps
    """

    def __init__(
        self, *, closed, plate_range, max_move, period_ns, timeout_ns, future_ns, rate_tolerance=1.5
    ):
        # missed ticks that spring the plate closed (see tick); at least one
        self.silent_ticks = max(1.0, timeout_ns / period_ns - 1.0)
        self.missed = 0
        self.closed = float(closed)
        self.plate_range = (float(plate_range[0]), float(plate_range[1]))
        self.max_move = float(max_move) * float(rate_tolerance)
        self.period_ns = int(period_ns)
        self.timeout_ns = int(timeout_ns)
        self.future_ns = int(future_ns)
        self.last_stamp: int | None = None
        self.last_value: float | None = None
        self.last_valid_ns: int | None = None
        self.applied = float(closed)
        self.pending: float | None = None
        self.rejected: dict = {}
        self.accepted = 0
        self.limp_home = False
        self.latched: str | None = None
        #: times the plate sprang closed, and the periods it spent closed (the run's cost
        #: of late commands: one command two periods late closes it for one period)
        self.limp_events = 0
        self.limp_ticks = 0

    def start(self, plate: float, now_ns: int):
        """Begin at the plate's present angle; the timeout runs from ``now_ns``."""
        self.applied = float(plate)
        self.last_value = float(plate)
        self.last_valid_ns = now_ns
        self.missed = 0

    def reject(self, why: str) -> str:
        """Count a command refused (by this gate or by its owner, e.g. a second publisher)."""
        self.rejected[why] = self.rejected.get(why, 0) + 1
        return why

    def offer(self, stamp_ns: int, value: float, now_ns: int) -> str | None:
        """Take a command, or say why not (the reason is counted)."""
        if not math.isfinite(value):
            return self.reject("not finite")
        if stamp_ns > now_ns + self.future_ns:
            return self.reject("stamp in the future")
        if stamp_ns < now_ns - self.timeout_ns:
            return self.reject("stamp too old")
        if self.last_stamp is not None and stamp_ns <= self.last_stamp:
            return self.reject("stamp not newer than the last command")
        lo, hi = self.plate_range
        if not lo - 1e-9 <= value <= hi + 1e-9:
            return self.reject("outside the plate stops")
        if self.last_value is not None:
            periods = (
                1.0
                if self.last_stamp is None
                else max(1.0, (stamp_ns - self.last_stamp) / self.period_ns)
            )
            if abs(value - self.last_value) > self.max_move * periods + 1e-9:
                return self.reject("faster than the stepper can move")
        self.last_stamp = stamp_ns
        self.last_value = float(value)
        self.pending = float(value)
        self.last_valid_ns = now_ns
        self.accepted += 1
        return None

    def latch(self, reason: str):
        """Spring the plate closed until :meth:`clear` (e.g. a second command publisher)."""
        if self.latched is None:
            self.latched = reason

    def clear(self):
        """Clear a latched limp-home (an explicit re-activation)."""
        self.latched = None

    def tick(self, now_ns: int) -> float:
        """The command the plate follows over the next period.

        A tick with no valid command since the last one is a missed period.  The
        command a tick takes arrived within the period before it, so after
        ``timeout_ns / period_ns - 1`` missed ticks in a row (2 of a 3-period
        timeout; at least 1) the last command arrived between that many and
        ``timeout_ns / period_ns`` periods ago: the plate springs closed then,
        within the timeout of the last command (in real time, 33 ms after a
        command that came 3 ms into its period).  A single command as late as two
        periods costs one period of closed plate, not a trip: the next valid
        command is followed again.
        """
        self.missed = 0 if self.pending is not None else self.missed + 1
        silent = self.last_valid_ns is None or self.missed >= self.silent_ticks - 1e-9
        was = self.limp_home
        self.limp_home = silent or self.latched is not None
        if self.limp_home:
            self.limp_events += not was
            self.limp_ticks += 1
            self.pending = None
            self.applied = self.closed
        elif self.pending is not None:
            self.applied = self.pending
            self.pending = None
        return self.applied
