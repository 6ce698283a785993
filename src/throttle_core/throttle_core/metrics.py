"""Metrics on plain arrays: tracking error, surfaces, estimates, throttle activity, timing.

Every function takes numpy arrays (time in s, signals in SI) and returns plain
floats, so the same numbers come out of an offline run and of a bag.
"""

from __future__ import annotations

import numpy as np

from .units import rad_s_to_rpm, rad_to_deg


def _after(t, settle):
    return np.asarray(t) >= settle


def tracking_error(t, speed, speed_des, settle=1.0) -> dict:
    """RMS and peak of ``speed - speed_des`` after ``settle`` [s], in rpm (per draw if 2-D);
    NaN when nothing lies after ``settle`` (a bag that lost the run after its start)."""
    mask = _after(t, settle)
    if not mask.any():
        nan = np.full(np.shape(speed)[1:], np.nan) if np.ndim(speed) > 1 else float("nan")
        return {"rms_rpm": nan, "peak_rpm": nan, "mean_rpm": nan}
    err = rad_s_to_rpm(np.asarray(speed)[mask] - np.asarray(speed_des)[mask])
    return {
        "rms_rpm": np.sqrt(np.mean(err**2, axis=0)),
        "peak_rpm": np.max(np.abs(err), axis=0),
        "mean_rpm": np.mean(err, axis=0),
    }


def surface_stats(t, s, settle=1.0) -> dict:
    """RMS and peak of a sliding surface after ``settle`` (NaN when nothing lies after it)."""
    s = np.asarray(s)[_after(t, settle)]
    if s.size == 0:
        return {"rms": float("nan"), "peak": float("nan")}
    return {"rms": float(np.sqrt(np.mean(s**2))), "peak": float(np.max(np.abs(s)))}


def decay_rate(t, s, t0, t1) -> float:
    """Fitted ``lambda`` [1/s] of ``|s| ~ exp(-lambda t)`` over ``[t0, t1]`` (log-linear fit)."""
    t = np.asarray(t)
    mask = (t >= t0) & (t <= t1)
    slope = np.polyfit(t[mask], np.log(np.abs(np.asarray(s)[mask])), 1)[0]
    return float(-slope)


def convergence(t, estimate, true_value, band=0.05) -> dict:
    """First time after which ``|estimate/true - 1|`` stays within ``band``; final ratio.

    ``time_s`` is ``inf`` if the estimate never settles in the band.
    """
    ratio = np.asarray(estimate) / true_value
    outside = np.abs(ratio - 1.0) > band
    if not outside.any():
        time = float(t[0])
    elif outside[-1]:
        time = float("inf")
    else:
        time = float(t[np.nonzero(outside)[0][-1] + 1])
    return {"time_s": time, "final_ratio": float(ratio[-1]), "band": band}


def roughness(t, x, settle=0.0) -> float:
    """RMS of the second difference per sample^2 of ``x``: how jagged a trajectory is."""
    x = np.asarray(x)[_after(t, settle)]
    return float(np.sqrt(np.mean(np.diff(x, 2) ** 2)))


def harmonics(t, x, freq_hz, count=6, settle=0.0):
    """The least-squares fit of ``x`` after ``settle`` by a mean and ``count`` harmonics of
    ``freq_hz``: ``(fit, phasors)``, ``fit`` on those samples and ``phasors[k-1]`` the complex
    amplitude of harmonic ``k``, ``x ~ mean + sum Re(phasor*exp(j*2*pi*k*f*t))``."""
    mask = _after(t, settle)
    tt, xx = np.asarray(t, dtype=float)[mask], np.asarray(x, dtype=float)[mask]
    cols = [np.ones_like(tt)]
    for k in range(1, count + 1):
        w = 2.0 * np.pi * k * freq_hz * tt
        cols += [np.cos(w), np.sin(w)]
    basis = np.column_stack(cols)
    coef = np.linalg.lstsq(basis, xx, rcond=None)[0]
    return basis @ coef, coef[1::2] - 1j * coef[2::2]


def throttle_activity(t, plate, settle=1.0) -> dict:
    """Mean absolute plate rate [deg/s] and travel [deg] after ``settle``."""
    t = np.asarray(t)
    mask = _after(t, settle)
    travel = float(np.sum(np.abs(np.diff(rad_to_deg(np.asarray(plate)[mask])))))
    span = float(t[mask][-1] - t[mask][0]) if mask.sum() > 1 else 0.0
    return {"travel_deg": travel, "mean_rate_deg_s": travel / span if span > 0 else 0.0}


def latency_stats(latency_s) -> dict:
    """Median, p99 and max of latencies [s], reported in ms."""
    lat = np.asarray(latency_s, dtype=float)
    lat = lat[np.isfinite(lat)]
    if lat.size == 0:
        return {
            "count": 0,
            "median_ms": float("nan"),
            "p99_ms": float("nan"),
            "max_ms": float("nan"),
        }
    return {
        "count": int(lat.size),
        "median_ms": float(np.median(lat) * 1e3),
        "p99_ms": float(np.percentile(lat, 99) * 1e3),
        "max_ms": float(np.max(lat) * 1e3),
    }
