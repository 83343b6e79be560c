"""Activation dynamics: neural excitation u(t) → activation a(t) (§2.2.1, Eq. 2.1–2.3).

    da/dt = (u − a)(c1·u + c2)   if u ≥ a
          = (u − a)·c2           if u < a
    c1 = 1/tau_rise − 1/tau_fall,  c2 = 1/tau_fall

(Raasch et al.'s form, stable for u outside [0, 1].) Times in seconds,
``a`` and ``u`` dimensionless. Everything broadcasts over muscles and frames.

For a constant u the equation is linear in a on one branch: a relaxes
exponentially towards u with rate ``k = c1·u + c2`` (rising, = 1/tau_rise at
u = 1) or ``k = c2`` (falling), and never crosses u, so the branch does not
change. With u held constant on each sample interval (zero-order hold) the
forward map is therefore exact,

    a(t + h) = u + (a(t) − u) · exp(−k h),

and so is its inverse (the excitation that carries a(t) to a(t + h)). The
inverse with 0 ≤ u ≤ 1 gives the per-frame bounds on a of Ackermann's
Modified Static Optimization (the thesis's future work, Eq. 5.1):
``a_prev·exp(−h/tau_fall) ≤ a ≤ 1 − (1 − a_prev)·exp(−h/tau_rise)``.
"""

from __future__ import annotations

import numpy as np

from muscles.arguments import ArgumentError, fraction, non_negative, positive, real


def _rate_constants(tau_rise, tau_fall, function="activation"):
    """c1 = 1/tau_rise − 1/tau_fall and c2 = 1/tau_fall [1/s] (Eq. 2.2, 2.3) from the time constants [s] > 0."""
    tau_rise = positive(function, "tau_rise", tau_rise, "[s]")
    tau_fall = positive(function, "tau_fall", tau_fall, "[s]")
    return 1.0 / tau_rise - 1.0 / tau_fall, 1.0 / tau_fall


def activation_derivative(a, u, tau_rise, tau_fall):
    """da/dt [1/s] for activation ``a`` and excitation ``u`` (Eq. 2.1–2.3).

    ``a`` and ``u`` must be finite but may leave [0, 1]: this is the right-hand side an integrator
    evaluates at its stages, which overshoot, and Raasch's form is stable there.
    """
    f = "activation_derivative"
    c1, c2 = _rate_constants(tau_rise, tau_fall, f)
    a, u = real(f, "a", a), real(f, "u", u)
    return (u - a) * np.where(u >= a, c1 * u + c2, c2)


def activation_step(a, u, h, tau_rise, tau_fall, *, check: bool = True):
    """Activation [-] after ``h`` seconds of constant excitation ``u``, starting at ``a`` (Eq. 2.1, exact).

    ``a(h) = u + (a − u)·exp(−k·h)`` with k = c1·u + c2 if u ≥ a, else c2; times in seconds,
    ``a`` in [0, 1], ``h`` >= 0. ``check=False`` skips the argument checks (for a caller that
    checked them once, e.g. at every step of an integrator: a bad argument then gives a wrong
    number, not an error).
    """
    if check:
        f = "activation_step"
        c1, c2 = _rate_constants(tau_rise, tau_fall, f)
        a, u, h = fraction(f, "a", a), real(f, "u", u), non_negative(f, "h", h, "[s]")
    else:
        tau_rise, tau_fall = np.asarray(tau_rise, dtype=float), np.asarray(tau_fall, dtype=float)
        c1, c2 = 1.0 / tau_rise - 1.0 / tau_fall, 1.0 / tau_fall
        a, u = np.asarray(a, dtype=float), np.asarray(u, dtype=float)
    k = np.where(u >= a, c1 * u + c2, c2)
    return u + (a - u) * np.exp(-k * h)


def integrate_activation(t, u, a0, tau_rise, tau_fall):
    """Activation at the sample times ``t`` for sampled excitation ``u`` (zero-order hold).

    Args:
        t: ``(n,)`` increasing times [s].
        u: ``(n, ...)`` excitation at those times; ``u[i]`` holds on [t[i], t[i+1]).
        a0: activation at ``t[0]`` in [0, 1], broadcastable to ``u[0]``.

    Returns:
        ``a`` with the shape of ``u``, ``a[0] = a0``; exact for the held excitation.
    """
    f = "integrate_activation"
    _rate_constants(tau_rise, tau_fall, f)
    t = _sample_times(f, t)
    u = real(f, "u", u)
    if u.ndim == 0 or len(t) != len(u):
        raise ArgumentError(f, "t", f"must hold one time per row of u ({u.shape[0] if u.ndim else 0} rows)", len(t))
    a0 = fraction(f, "a0", a0)
    a = np.empty(u.shape)
    try:
        a[0] = a0
    except ValueError:
        raise ArgumentError(f, "a0", f"must broadcast to u[0] of shape {u.shape[1:]}", a0.shape) from None
    for i in range(len(t) - 1):
        a[i + 1] = activation_step(a[i], u[i], t[i + 1] - t[i], tau_rise, tau_fall, check=False)
    return a


def _sample_times(function: str, t, minimum: int = 1) -> np.ndarray:
    """``t`` as a 1-D array of at least ``minimum`` finite, strictly increasing times [s]."""
    t = real(function, "t", t, unit="[s]")
    if t.ndim != 1 or len(t) < minimum:
        raise ArgumentError(function, "t", f"must be 1-D with at least {minimum} time(s)", t.shape)
    if np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0)) + 1
        raise ArgumentError(function, "t", "must be strictly increasing", float(t[i]), i)
    return t


def _falling_excitation(a0, a1, h, c2):
    """The constant u < a that carries a0 to a1 in h seconds on the falling branch (rate c2 [1/s])."""
    decay = np.exp(-c2 * h)
    return (a1 - a0 * decay) / (1.0 - decay)


def excitation_from_activation(t, a, tau_rise, tau_fall):
    """The excitation that produces the activation history ``a`` (inverse of Eq. 2.1).

    Exact inverse of :func:`integrate_activation`: ``u[i]`` is the constant
    excitation on [t[i], t[i+1]) that carries ``a[i]`` to ``a[i+1]``. When a
    falls, u < a and the falling branch gives u in closed form; when a rises,
    ``a1 = u + (a0 − u)·exp(−(c1·u + c2)·h)`` is increasing in u (for
    tau_rise ≤ tau_fall) and is solved to machine precision, every interval at
    once, by scipy's elementwise bracketing root finder.

    Returns:
        ``u`` of shape ``(n − 1, ...)``: one excitation per sample interval.
        Values outside [0, 1] mean the activation history is not reachable
        with a physiological excitation; NaN, that no constant excitation
        reaches ``a[i+1]`` (possible only for tau_rise > tau_fall).
    """
    f = "excitation_from_activation"
    c1, c2 = _rate_constants(tau_rise, tau_fall, f)
    t = _sample_times(f, t, minimum=2)
    a = fraction(f, "a", a)
    if a.ndim == 0 or len(t) != len(a):
        raise ArgumentError(f, "t", f"must hold one time per row of a ({a.shape[0] if a.ndim else 0} rows)", len(t))
    h = np.diff(t).reshape((-1,) + (1,) * (a.ndim - 1))
    a0, a1 = a[:-1], a[1:]
    h, c1, c2 = np.broadcast_arrays(h, c1, c2, a0)[:3]
    u = _falling_excitation(a0, a1, h, c2)
    rising = a1 >= a0
    if np.any(rising):
        # scipy.optimize costs 0.2 s of start-up (python -X importtime), and only this inverse needs it here
        from scipy.optimize import elementwise

        args = (a0[rising], a1[rising], c1[rising], c2[rising], h[rising])
        lo = args[0]                    # u = a0 reaches a0 <= a1
        bracket = elementwise.bracket_root(_rising_shortfall, lo, np.maximum(args[1], lo) + 1.0, xmin=lo, args=args)
        root = elementwise.find_root(_rising_shortfall, bracket.bracket, args=args)
        u[rising] = np.where(bracket.success & root.success, root.x, np.nan)
    return u


def _rising_shortfall(u, a0, a1, c1, c2, h):
    """a(h) − a1 for constant excitation u from a0 on the rising branch (Eq. 2.1, u ≥ a)."""
    return u + (a0 - u) * np.exp(-(c1 * u + c2) * h) - a1


def activation_bounds(a_prev, dt, tau_rise, tau_fall):
    """Bounds [-] on the activation ``dt`` seconds after ``a_prev`` [-] implied by 0 ≤ u ≤ 1.

    Lower bound: u = 0 for ``dt``, ``a_prev·exp(−dt/tau_fall)``; upper bound:
    u = 1, ``1 − (1 − a_prev)·exp(−dt/tau_rise)`` (since c1 + c2 = 1/tau_rise).
    These are the per-frame activation bounds of Ackermann's Modified Static
    Optimization (thesis Eq. 5.1). Returns ``(lower, upper)``.
    """
    f = "activation_bounds"
    c1, c2 = _rate_constants(tau_rise, tau_fall, f)
    a_prev, dt = fraction(f, "a_prev", a_prev), non_negative(f, "dt", dt, "[s]")
    lower = a_prev * np.exp(-c2 * dt)
    upper = 1.0 - (1.0 - a_prev) * np.exp(-(c1 + c2) * dt)
    return lower, upper
