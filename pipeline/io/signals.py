"""Signals sampled in time: interpolating splines, uniform resampling, low-pass filters.

Splines
    :func:`natural_spline` is the interpolating spline of odd degree with natural end
    conditions (derivatives (degree+1)/2 … degree−1 zero at both ends), scipy's
    ``make_interp_spline``: the zero-smoothing limit of Woltring's GCVSPL, which OpenSim's
    ``GCVSpline`` fits with its default error variance 0. Quintic for motions
    (:class:`pipeline.io.motion.MeasuredMotion`), cubic for external loads.

Filters
    :func:`lowpass` is a zero-lag Butterworth filter (``scipy.signal.sosfiltfilt``)
    of total order ``order`` (``order/2`` each way, the biomechanics convention
    "4th-order zero-lag Butterworth"), padded by odd reflection
    (``2·x0 − x[k]``, as OpenSim pads). One pass of an order-n Butterworth
    has ``|H|² = 1/(1 + (w/wc)^(2n))`` (w in the pre-warped frequency
    ``tan(π f T)``); forwards and backwards squares that, so at the cutoff the
    gain is 1/2 (−6.02 dB), not 1/√2. The −3 dB point lies at
    ``tan(π f T) = tan(π fc T)·(√2 − 1)^(1/(2n))``: 0.802·fc for ``order=4``
    (n = 2), 0.863·fc for OpenSim's filter (n = 3), see :func:`minus3db_frequency`.

    :func:`opensim_lowpass` reproduces what OpenSim's InverseDynamicsTool does
    with ``lowpass_cutoff_frequency_for_coordinates`` (read from the OpenSim
    sources, InverseDynamicsTool::run, Storage::pad, Storage::lowpassIIR,
    Storage::resample, Signal::Pad, Signal::LowpassIIR, GCVSplineSet):

    1. ``Storage::pad(n/2)`` (integer division): ``n//2`` samples prepended and
       appended by reflecting and negating about the end samples, time included
       (so the padded time runs on the same step before the first sample);
    2. ``Storage::lowpassIIR(fc)``: ``dtmin`` = the smallest time step; if the
       mean step exceeds it by more than machine epsilon (any rounding in the
       file's time column does), the padded storage is resampled on
       ``t0 + dtmin, t0 + 2·dtmin, …`` (by repeated addition, while
       ``t <= t_end``) through a quintic GCVSpline of the padded data;
       then ``Signal::LowpassIIR``: a 3rd-order Butterworth IIR
       (bilinear transform, pre-warped at fc, sample interval dtmin: the
       coefficients of ``scipy.signal.butter(3, 2·fc·dtmin)``) run
       forwards, then backwards, each pass starting from its first three raw
       samples (the first three outputs are the inputs);
    3. degrees -> radians for rotational coordinates (linear, so the order
       does not matter);
    4. ``GCVSplineSet(5, storage)``: quintic interpolating splines, whose
       derivatives give the speeds and accelerations;
    5. the frames solved are the resampled grid times between the requested
       start and end (``Storage::findIndex``: the last grid time <= t), which
       is why gait2392_walk1_inverse_dynamics.csv starts at 0.39999934 s, in
       the padding before the first IK frame at 0.5 s
       (:meth:`pipeline.io.motion.MeasuredMotion.opensim_times`).

    Remaining differences: the quintic splines here are scipy B-splines with
    natural end conditions rather than Woltring's GCVSPL with error variance
    0 (GCVSPL stops its search at a tiny but non-zero smoothing, so values
    differ at round-off level); IIR states are set with ``scipy.signal.lfiltic``
    (direct form II transposed vs OpenSim's direct form I, round-off level);
    a cutoff at or above half the sampling frequency raises InputError where
    OpenSim silently uses 0.49·fs; OpenSim's resampling limit
    (MAX_RESAMPLE_SIZE) is not modelled.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.interpolate import make_interp_spline

from pipeline.errors import InputError

QUINTIC_POINTS = 6
"""Samples a quintic spline needs."""

OPENSIM_FILTER_ORDER = 3
"""Order of each pass of OpenSim's Signal::LowpassIIR (a Butterworth, bilinear transform pre-warped at the cutoff)."""

_UNIFORM_TOLERANCE = 0.05  # of a step: timestamps rounded in the file still count as uniform


# ---------------------------------------------------------------------------
# Splines
# ---------------------------------------------------------------------------

def _scipy_signal():
    """scipy.signal, imported by the filters that use it: it costs 0.3–0.8 s of start-up (it imports
    scipy.stats; python -X importtime), which a study that filters nothing does not pay."""
    import scipy.signal

    return scipy.signal


def natural_spline(time: np.ndarray, values: np.ndarray, degree: int = 5):
    """Interpolating spline of odd ``degree`` with natural end conditions, along axis 0.

    Derivatives of order (degree+1)/2 … degree−1 vanish at both ends: the
    zero-smoothing limit of Woltring's GCVSPL (OpenSim's GCVSpline).
    """
    values = np.asarray(values, dtype=float)
    if degree == 1:
        return make_interp_spline(time, values, k=1, axis=0)
    zero = np.zeros(values.shape[1:])
    ends = [(j, zero) for j in range((degree + 1) // 2, degree)]
    return make_interp_spline(time, values, k=degree, bc_type=(ends, ends), axis=0)


def uniform_step(time: np.ndarray, file: str | Path | None = None) -> float:
    """The sampling interval [s] of ``time``; InputError if the samples are not uniform.

    Timestamps within 5 % of a step of the uniform grid (rounding in a file)
    count as uniform.
    """
    time = np.asarray(time, dtype=float)
    n = len(time)
    if n < 2:
        raise InputError("needs at least two samples to know the sampling rate", file=file, item="time")
    dt = (time[-1] - time[0]) / (n - 1)
    if not dt > 0:
        raise InputError("time does not increase", file=file, item="time")
    deviation = np.max(np.abs(time - (time[0] + dt * np.arange(n))))
    if deviation > _UNIFORM_TOLERANCE * dt:
        raise InputError(f"samples are not uniform in time (off a {dt:.6g} s grid by up to {deviation:.3g} s)",
                         file=file, item="time",
                         fix="resample first (pipeline.io.signals.resample_uniform) or use MeasuredMotion.filtered")
    return float(dt)


def resample_uniform(time, values, dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Values on the uniform grid ``t0, t0 + dt, …`` (<= the last time) by quintic interpolation.

    ``dt`` defaults to the mean step. Returns ``(time, values)``.
    """
    time = np.asarray(time, dtype=float)
    values = np.asarray(values, dtype=float)
    if dt is None:
        dt = (time[-1] - time[0]) / (len(time) - 1)
    n = int(np.floor((time[-1] - time[0]) / dt * (1 + 1e-12))) + 1
    grid = time[0] + dt * np.arange(n)
    grid[-1] = min(grid[-1], time[-1])
    return grid, natural_spline(time, values, 5 if len(time) >= QUINTIC_POINTS else 1)(grid)


# ---------------------------------------------------------------------------
# Filters
# ---------------------------------------------------------------------------

def _check_cutoff(cutoff_hz: float, fs: float, file=None) -> None:
    if not (np.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise InputError(f"cutoff {cutoff_hz!r} Hz must be a positive number", file=file, item="cutoff_hz")
    if cutoff_hz >= 0.5 * fs:
        raise InputError(f"cutoff {cutoff_hz:g} Hz is not below half the sampling rate ({fs:g} Hz)",
                         file=file, item="cutoff_hz", fix=f"choose a cutoff below {0.5 * fs:g} Hz")


def lowpass(time, values, cutoff_hz: float = 6.0, order: int = 4) -> np.ndarray:
    """Zero-lag Butterworth low-pass of ``values`` (along axis 0), uniformly sampled at ``time`` [s].

    ``order``: total order of the forward–backward filter (even; each pass
    has order/2). The gain is 1/2 at ``cutoff_hz`` and 1/√2 at
    :func:`minus3db_frequency`. Padding: odd reflection about the end samples.
    Non-uniform ``time`` raises InputError (resample first).
    """
    values = np.asarray(values, dtype=float)
    if order < 2 or order % 2:
        raise InputError(f"order {order!r} must be even and >= 2 (the forward and backward passes "
                         "each have order/2)", item="order")
    dt = uniform_step(time)
    fs = 1.0 / dt
    _check_cutoff(cutoff_hz, fs)
    signal = _scipy_signal()
    sos = signal.butter(order // 2, cutoff_hz / (0.5 * fs), output="sos")
    n = values.shape[0]
    padlen = min(n - 1, max(3 * (order + 1), int(round(fs / cutoff_hz))))
    return signal.sosfiltfilt(sos, values, axis=0, padtype="odd", padlen=padlen)


def minus3db_frequency(cutoff_hz: float, order: int, fs: float) -> float:
    """Frequency [Hz] where a forward–backward Butterworth of total ``order`` passes 1/√2.

    Each pass (order n = order/2) has ``|H|² = 1/(1 + (tan(πfT)/tan(πfcT))^(2n))``;
    the two passes give ``|H|²`` in amplitude, equal to 1/√2 where
    ``tan(πfT) = tan(πfcT)·(√2 − 1)^(1/(2n))``. OpenSim's filter: ``order=6``.
    """
    n = order / 2
    T = 1.0 / fs
    return float(np.arctan(np.tan(np.pi * cutoff_hz * T) * (np.sqrt(2.0) - 1.0) ** (1 / (2 * n))) / (np.pi * T))


def _opensim_pass(x: np.ndarray, b: np.ndarray, a: np.ndarray) -> np.ndarray:
    """One causal pass (along axis 0 of (n, m) ``x``) started as OpenSim starts it: y[0:3] = x[0:3],
    the recursion from sample 3 on with those samples as its past inputs and outputs."""
    past = x[2::-1]
    signal = _scipy_signal()
    zi = np.column_stack([signal.lfiltic(b, a, y=column, x=column) for column in past.T])
    recursion, _ = signal.lfilter(b, a, x[3:], axis=0, zi=zi)
    return np.concatenate([x[:3], recursion])


def opensim_pad(time: np.ndarray, values: np.ndarray, pad: int) -> tuple[np.ndarray, np.ndarray]:
    """Storage::pad: ``pad`` samples each side, reflected and negated about the end samples."""
    if pad == 0:
        return time, values
    if pad > len(time) - 1:
        raise InputError(f"cannot pad {pad} samples onto {len(time)}", item="pad")

    def odd(x):
        head = 2 * x[0] - x[pad:0:-1]
        tail = 2 * x[-1] - x[-2:-pad - 2:-1]
        return np.concatenate([head, x, tail])

    return odd(time), odd(values)


def opensim_lowpass(time, values, cutoff_hz: float = 6.0) -> tuple[np.ndarray, np.ndarray]:
    """OpenSim InverseDynamicsTool coordinate filtering (see the module docstring, steps 1–2).

    Returns ``(time, values)`` on OpenSim's padded, possibly resampled grid,
    filtered by the 3rd-order forward–backward Butterworth (gain 1/2 at the
    cutoff). ``values`` has shape (n,) or (n, m).
    """
    time = np.asarray(time, dtype=float)
    values = np.asarray(values, dtype=float)
    one_d = values.ndim == 1
    v = values.reshape(len(time), -1)
    t, v = opensim_pad(time, v, len(time) // 2)
    steps = np.diff(t)
    dtmin = float(steps.min())
    if not dtmin > np.finfo(float).eps:
        raise InputError("time steps too small to resample", item="time")
    mean_step = (t[-1] - t[0]) / (len(t) - 1)
    if mean_step - dtmin > np.finfo(float).eps:
        # t0, t0 + dtmin, … by repeated addition, as OpenSim steps (cumsum adds in sequence)
        grid = np.cumsum(np.r_[t[0], np.full(int(np.ceil((t[-1] - t[0]) / dtmin)) + 1, dtmin)])
        grid = grid[grid <= t[-1]]
        v = natural_spline(t, v, 5)(grid)
        t = grid
    _check_cutoff(cutoff_hz, 1.0 / dtmin)
    b, a = _scipy_signal().butter(OPENSIM_FILTER_ORDER, 2 * cutoff_hz * dtmin)   # Signal::LowpassIIR's coefficients
    forward = _opensim_pass(v, b, a)
    filtered = _opensim_pass(forward[::-1], b, a)[::-1]
    return t, (filtered[:, 0] if one_d else filtered)
