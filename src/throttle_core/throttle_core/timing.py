"""Time in the graph, without ROS: stamp checks, sample matching, watchdog, loop statistics.

One clock rule everywhere: a node judges every stamp against its own clock
(ROS time: the system clock in real time, ``/clock`` in lock-step), in
integer nanoseconds.

* :class:`StampGate` refuses a stamp from the future (beyond a tolerance) and,
  in real time, one older than the staleness limit; refused messages never
  reach the matching, so a flood of them cannot fill it.
* :class:`SampleSync` collects one message per input for each sample stamp and
  hands over a sample when it is complete; it holds a bounded number of
  incomplete samples.
* :class:`LaggedInput` is an input used one sample late (the estimates).
* :class:`Watchdog` says when the newest accepted sample is too old, judged
  at the time the check was due: a node that was stalled itself (its queue
  unread) does not blame its inputs.
* :class:`LoopStats` measures period, jitter, compute time and latency.
* :class:`Health` changes level only on a change of state, with hysteresis.
"""

from __future__ import annotations

import math
import time
from collections import deque

import numpy as np

#: Diagnostic levels, as diagnostic_msgs/DiagnosticStatus orders them.
OK, WARN, ERROR, STALE = "OK", "WARN", "ERROR", "STALE"


class StampGate:
    """Accept a stamp only inside ``[now - max_age, now + future]`` (``max_age`` None: no limit).

    In lock-step the node's clock follows ``/clock``, whose messages race the
    data they stamp; a stamp up to ``future`` past the newest accepted one is
    then accepted too (``follow_samples``), so a late ``/clock`` tick cannot
    drop a sample.
    """

    def __init__(self, future_ns: int, max_age_ns: int | None, follow_samples: bool = False):
        self.future_ns = int(future_ns)
        self.max_age_ns = None if max_age_ns is None else int(max_age_ns)
        self.follow_samples = follow_samples
        self.newest: int | None = None
        self.refused = {"future": 0, "stale": 0}

    def check(self, stamp_ns: int, now_ns) -> str | None:
        """None if accepted, else why not ('future' or 'stale'; counted).

        ``now_ns`` is the receiver's clock [ns], or a callable giving it (read
        only when needed: in lock-step a stamp within a period of the newest
        sample is decided without it).
        """
        if (
            self.follow_samples
            and self.newest is not None
            and stamp_ns <= self.newest + self.future_ns
            and self.max_age_ns is None
        ):
            self.newest = max(self.newest, stamp_ns)
            return None
        if callable(now_ns):
            now_ns = now_ns()
        horizon = now_ns
        if self.follow_samples and self.newest is not None and self.newest > horizon:
            horizon = self.newest
        if stamp_ns > horizon + self.future_ns:
            self.refused["future"] += 1
            return "future"
        if self.max_age_ns is not None and stamp_ns < now_ns - self.max_age_ns:
            self.refused["stale"] += 1
            return "stale"
        if self.newest is None or stamp_ns > self.newest:
            self.newest = stamp_ns
        return None


class SampleSync:
    """Collect one value per required input for each sample stamp; call back when complete.

    Samples complete in stamp order; an incomplete sample older than a
    completed one is dropped (and counted).  A value for a stamp at or before
    the last completed sample is late: dropped, counted and reported to
    ``on_late``.  At most ``max_pending`` incomplete samples are held; beyond
    that the oldest goes.
    """

    def __init__(self, required, callback, max_pending: int = 16, on_late=None):
        self.required = tuple(required)
        self.callback = callback
        self.on_late = on_late
        self.max_pending = max_pending
        self.pending: dict[int, dict] = {}
        self.dropped = 0
        self.late = 0
        self.last_stamp: int | None = None

    def put(self, name: str, stamp_ns: int, value):
        """One input's value for sample ``stamp_ns``."""
        if self.last_stamp is not None and stamp_ns <= self.last_stamp:
            self.late += 1
            if self.on_late is not None:
                self.on_late(name, stamp_ns)
            return
        slot = self.pending.get(stamp_ns)
        if slot is None:
            slot = self.pending[stamp_ns] = {}
        slot[name] = value
        if len(slot) == len(self.required):
            for stamp in [s for s in self.pending if s < stamp_ns]:
                del self.pending[stamp]
                self.dropped += 1
            del self.pending[stamp_ns]
            self.last_stamp = stamp_ns
            self.callback(stamp_ns, slot)
        elif len(self.pending) > self.max_pending:
            del self.pending[min(self.pending)]
            self.dropped += 1

    def reset(self):
        """Forget pending samples and the last stamp (a node re-activated)."""
        self.pending.clear()
        self.last_stamp = None


class LaggedInput:
    """An input used one sample late: the value stamped with the previous sample.

    With ``wait`` (lock-step) a sample is processed only once the value
    stamped with the previously processed sample has arrived, so runs are
    deterministic; in real time the newest value is used.
    """

    def __init__(self, wait: bool, initial):
        self.wait = wait
        self.value = initial
        self.stamp: int | None = None

    def update(self, stamp_ns: int, value):
        """A new value (kept if it is the newest)."""
        if self.stamp is None or stamp_ns > self.stamp:
            self.stamp, self.value = stamp_ns, value

    def ready(self, previous_stamp: int | None) -> bool:
        """May the sample after ``previous_stamp`` be processed now?"""
        if not self.wait or previous_stamp is None:
            return True
        return self.stamp is not None and self.stamp >= previous_stamp


class LaggedSampler:
    """Process complete samples in order, each with the lagged inputs of the sample before.

    ``sample(stamp, values)`` queues a complete sample; ``lagged(name, stamp,
    value)`` records a lagged input.  In lock-step mode a sample waits until
    every lagged input stamped with the previously processed sample has
    arrived.
    """

    def __init__(self, wait: bool, initials: dict, process, max_queue: int = 16):
        self.inputs = {name: LaggedInput(wait, value) for name, value in initials.items()}
        self.process = process
        self.pending: deque = deque(maxlen=max_queue)
        self.previous: int | None = None

    def sample(self, stamp_ns: int, values: dict):
        """Queue a complete sample."""
        self.pending.append((stamp_ns, values))
        self._drain()

    def lagged(self, name: str, stamp_ns: int, value):
        """Record a lagged input's value."""
        self.inputs[name].update(stamp_ns, value)
        self._drain()

    def _drain(self):
        while self.pending and all(i.ready(self.previous) for i in self.inputs.values()):
            stamp, values = self.pending.popleft()
            self.previous = stamp
            self.process(stamp, values, {n: i.value for n, i in self.inputs.items()})

    def reset(self):
        """Forget queued samples and the previous stamp (the lagged values stay)."""
        self.pending.clear()
        self.previous = None


class Watchdog:
    """Is the newest sample too old?  Judged on the time its node was running, not stalled.

    ``feed(stamp_ns)`` records an accepted sample; ``check(now_ns, lateness_ns)``
    is called periodically with the check's own lateness (how much later than
    scheduled it runs).  A check that runs late ran late because its node was
    not running: the samples that arrived meanwhile are still in the node's
    queue, behind the check, and reach the node only after it.  So the time a
    node spent stalled since its newest sample is credited to the input: its
    age is ``now - newest - stalled``.  A node that was stalled itself (a
    machine that stopped every process for a moment) does not blame its inputs
    (the throttle driver's own timeout covers a stalled actuator), while an
    input that really stopped is caught by the first on-time check after the
    timeout, counting only time the node was running.
    """

    def __init__(self, timeout_ns: int, late_ns: int = 0):
        self.timeout_ns = int(timeout_ns)
        self.late_ns = int(late_ns)
        self.newest: int | None = None
        self.stalled_ns = 0
        self.deferred = 0

    def feed(self, stamp_ns: int):
        """A sample stamped ``stamp_ns`` was accepted."""
        if self.newest is None or stamp_ns > self.newest:
            self.newest = stamp_ns
            self.stalled_ns = 0

    def age_ns(self, now_ns: int) -> int | None:
        """Age of the newest sample, the node's own stalls not counted (None before the first)."""
        return None if self.newest is None else now_ns - self.newest - self.stalled_ns

    def check(self, now_ns: int, lateness_ns: int = 0) -> bool:
        """True when the input is stale, counting only the time the node was running."""
        if self.newest is None:
            return False
        raw = now_ns - self.newest - self.stalled_ns
        self.stalled_ns += max(int(lateness_ns), 0)
        age = raw - max(int(lateness_ns), 0)
        if age <= self.timeout_ns:
            if raw > self.timeout_ns:
                self.deferred += 1
            return False
        return True


class LoopStats:
    """Period, jitter, compute time and latency of a node's per-sample work (monotonic clock).

    Period, jitter and compute time over the last ``window`` samples; latency
    over the whole run, in a histogram of 0.1 ms bins up to 1 s, so a
    ten-minute run's p99 and maximum are exact to 0.1 ms without keeping every
    sample.  The samples of the last ``LATE_LISTED`` late answers are kept by
    their stamps (``late_stamps`` in the diagnostics), so a reader can tell
    when the loop ran late, not only how often.

    A sample that is never answered (:meth:`unanswered`: its command was lost,
    or refused on the way as too old) is late too, and counts in the latency
    percentiles above every answer: where more than 1 % of the samples went
    unanswered the p99 is infinite, and so is the maximum after one.
    """

    BIN_S = 1e-4
    BINS = 10_000
    LATE_LISTED = 32

    def __init__(self, period_s: float, window: int = 2000):
        self.period_s = period_s
        self.arrivals = deque(maxlen=window)
        self.compute = deque(maxlen=window)
        self.histogram = [0] * (self.BINS + 1)
        self.latency_count = 0
        self.latency_max = 0.0
        self.samples = 0
        self.late = 0
        self.never = 0
        self.late_stamps: deque = deque(maxlen=self.LATE_LISTED)

    def arrival(self, now: float | None = None):
        """A sample began (monotonic seconds)."""
        self.arrivals.append(time.monotonic() if now is None else now)
        self.samples += 1

    def done(self, started: float, latency: float | None = None, stamp_ns: int | None = None):
        """The sample's work ended; ``latency`` [s] from the sample's time, if known.

        ``stamp_ns``: the sample's stamp, kept if the answer was late."""
        self.compute.append(time.monotonic() - started)
        if latency is not None:
            self.answer(latency, stamp_ns)

    def answer(self, latency: float, stamp_ns: int | None = None):
        """A sample was answered ``latency`` [s] after its time."""
        self.latency_count += 1
        self.latency_max = max(self.latency_max, latency)
        self.histogram[min(int(latency / self.BIN_S), self.BINS)] += 1
        if latency > self.period_s:
            self._late(stamp_ns)

    def unanswered(self, stamp_ns: int | None = None):
        """A sample no answer came for: late, and slower than any answer in the percentiles."""
        self.latency_count += 1
        self.never += 1
        self._late(stamp_ns)

    def _late(self, stamp_ns):
        self.late += 1
        if stamp_ns is None:
            return
        stamp_ns = int(stamp_ns)
        if self.late_stamps and stamp_ns < self.late_stamps[-1]:
            # an unanswered sample is known late only later: the list stays in stamp order,
            # the newest LATE_LISTED kept
            kept = sorted([*self.late_stamps, stamp_ns])[-self.LATE_LISTED :]
            self.late_stamps = deque(kept, maxlen=self.LATE_LISTED)
        else:
            self.late_stamps.append(stamp_ns)

    def latency_percentile(self, q: float) -> float:
        """The ``q``-th percentile of the run's latencies [s] (bin upper edge; the
        maximum for the top bin; infinite where it falls on unanswered samples)."""
        if not self.latency_count:
            return math.nan
        need = q / 100.0 * self.latency_count
        total = 0
        for i, n in enumerate(self.histogram[:-1]):
            total += n
            if total >= need:
                return (i + 1) * self.BIN_S
        total += self.histogram[-1]
        return self.latency_max if total >= need else math.inf

    def values(self) -> dict:
        """The figures for diagnostics (ms)."""
        out = {"samples": self.samples, "late": self.late}
        if self.late_stamps:  # seconds to the microsecond, oldest first, space-separated
            out["late_stamps"] = " ".join(f"{t * 1e-9:.6f}" for t in self.late_stamps)
        if len(self.arrivals) > 2:
            periods = np.diff(np.asarray(self.arrivals))
            out["period_mean_ms"] = float(np.mean(periods) * 1e3)
            out["period_jitter_ms"] = float(np.std(periods) * 1e3)
            out["period_max_ms"] = float(np.max(periods) * 1e3)
        if self.compute:
            c = np.asarray(self.compute)
            out["compute_median_ms"] = float(np.median(c) * 1e3)
            out["compute_max_ms"] = float(np.max(c) * 1e3)
        if self.latency_count:
            out["latency_median_ms"] = self.latency_percentile(50) * 1e3
            out["latency_p99_ms"] = self.latency_percentile(99) * 1e3
            out["latency_max_ms"] = math.inf if self.never else self.latency_max * 1e3
            out["latency_count"] = self.latency_count
            out["unanswered"] = self.never
        return out


class Health:
    """A node's diagnostic level and message, changed only on a change of state.

    ``report(level, message)`` sets a condition; ``clear(level_was)`` ends one.
    A fault (ERROR) must be absent for ``clear_after`` consecutive samples
    before the level falls back (hysteresis), so a marginal input does not make
    the level flap every sample.  ``changed`` tells the caller to log.
    """

    def __init__(self, level=STALE, message="no data yet", clear_after: int = 25):
        self.level = level
        self.message = message
        self.clear_after = clear_after
        self._good = 0
        self.changes = 0

    def report(self, level: str, message: str) -> bool:
        """Set the level; True if the level changed (the caller logs)."""
        self._good = 0
        changed = level != self.level
        self.level, self.message = level, message
        self.changes += changed
        return changed

    def good(self, message: str) -> bool:
        """A good sample; True when the level returned to OK (after the hysteresis)."""
        if self.level == OK:
            self.message = message
            return False
        self._good += 1
        if self.level in (STALE, WARN) or self._good >= self.clear_after:
            self._good = 0
            self.level, self.message = OK, message
            self.changes += 1
            return True
        return False


def ns(seconds: float) -> int:
    """Seconds to integer nanoseconds."""
    return int(round(seconds * 1e9))


def periods(ns_value: int, period_s: float) -> float:
    """A duration in ns as a number of sample periods."""
    return ns_value * 1e-9 / period_s if math.isfinite(period_s) and period_s > 0 else math.nan
