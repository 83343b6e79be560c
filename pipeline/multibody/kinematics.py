"""Kinematic analysis per frame (thesis Eq. 3.7–3.14).

Positions: Newton–Raphson on Φ(q, t) = 0, Φq Δq = −Φ, solved exactly when Φq is square and
regular and in the least-squares / minimum-norm sense otherwise (Eq. 3.8, 3.38). Then
velocities Φq q̇ = ν and accelerations Φq q̈ = γ. Frames are processed in batches (all
frames' Newton iterations at once) from an exact forward-kinematics guess when every degree
of freedom is driven by an angle or a pose; otherwise frame after frame, each starting from
the previous solution extrapolated. A held posture (every driver the same at every frame) is
solved once.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pipeline.blas_threads import with_limited_blas_threads
from pipeline.errors import InputError
from pipeline.multibody.constraints import AngleDriver, ConstraintSet, PointDriver, PoseDriver


class KinematicsError(InputError):
    """A frame whose position analysis did not converge (names its time and residual)."""


@dataclass(frozen=True)
class DriverMotion:
    """Driver motions over frames ``time`` (n,) [s].

    ``angles``: joint → (θ, θ̇, θ̈) arrays (n,) [rad, rad/s, rad/s²] or a callable t → that tuple;
    ``points``: point-driver key (its label or link) → (p, v, a) arrays (n, 3) [m, m/s, m/s²] or callable;
    ``poses``: link → (p (n,3), R (n,3,3), v (n,3), ω (n,3), a (n,3), α (n,3)) or callable
    (origin position, velocity and acceleration, orientation, angular velocity and acceleration, ground).
    ``source`` names the file the motion came from, for error messages.
    """

    time: np.ndarray
    angles: dict = field(default_factory=dict)
    points: dict = field(default_factory=dict)
    poses: dict = field(default_factory=dict)
    source: str | None = None


@dataclass(frozen=True)
class KinematicsResult:
    """q, q̇, q̈ (n, n_q) per frame, Newton iterations and final residual max|Φ| per frame."""

    time: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    values: dict


def _evaluate(item, time, shapes, name, source):
    n = len(time)
    if callable(item):
        try:
            out = item(time)
            out = tuple(np.broadcast_to(np.asarray(o, float), (n,) + s) for o, s in zip(out, shapes))
        except (ValueError, TypeError):
            rows = [item(float(t)) for t in time]
            out = tuple(np.array([r[k] for r in rows], float).reshape((n,) + s) for k, s in enumerate(shapes))
    else:
        if len(item) != len(shapes):
            raise InputError(f"needs {len(shapes)} arrays (value, rate, acceleration…), got {len(item)}",
                             file=source, item=name)
        out = []
        for o, s in zip(item, shapes):
            a = np.asarray(o, float)
            if a.shape != (n,) + s:
                raise InputError(f"array of shape {a.shape}, expected {(n,) + s}", file=source, item=name)
            out.append(a)
        out = tuple(out)
    for a in out:
        if not np.all(np.isfinite(a)):
            bad = int(np.argwhere(~np.isfinite(a.reshape(n, -1)))[0, 0])
            raise InputError(f"value is NaN or infinite at t = {time[bad]:.6g} s", file=source, item=name,
                             fix="fill or cut the gap in the motion")
    return out


def driver_values(cs: ConstraintSet, motion: DriverMotion) -> dict:
    """Driver name → per-frame arrays, validated (NaN, time, missing driver → InputError)."""
    src = motion.source
    time = np.asarray(motion.time, float)
    if time.ndim != 1 or len(time) == 0:
        raise InputError("time must be a non-empty 1-D array", file=src, item="time")
    if not np.all(np.isfinite(time)):
        raise InputError("time holds NaN or infinite values", file=src, item="time")
    if np.any(np.diff(time) <= 0):
        k = int(np.argmax(np.diff(time) <= 0))
        raise InputError(f"time is not increasing at row {k + 1} (t = {time[k + 1]:.6g} s after {time[k]:.6g} s)",
                         file=src, item="time", fix="sort the rows and remove duplicates")
    values = {}
    for d in cs.drivers:
        if isinstance(d, AngleDriver):
            table, key, shapes = motion.angles, d.joint, ((), (), ())
        elif isinstance(d, PointDriver):
            table, key, shapes = motion.points, d.key, ((3,), (3,), (3,))
        else:
            table, key, shapes = motion.poses, d.link, ((3,), (3, 3), (3,), (3,), (3,), (3,))
        if key not in table:
            raise InputError(f"the motion has no values for driven {type(d).__name__[:-6].lower()} '{key}'",
                             file=src, item=key, fix="add its column or drop the driver")
        values[d.name] = _evaluate(table[key], time, shapes, key, src)
    return values


def _slice_values(values, idx):
    return {k: tuple(a[idx] for a in v) for k, v in values.items()}


def solve_linear(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b per frame (A (n, m, k), b (n, m)): exact (LU, ``np.linalg.solve``) if A is square
    and every frame regular, else the minimum-norm least-squares solution (SVD, ``np.linalg.pinv``
    with rcond = 1e-12) for every frame (Eq. 3.8, 3.38). Both are batched over frames, which
    ``scipy.linalg.lstsq`` is not."""
    if A.shape[1] == A.shape[2]:
        try:
            x = np.linalg.solve(A, b[..., None])[..., 0]
            if np.all(np.isfinite(x)):
                return x
        except np.linalg.LinAlgError:      # a singular frame
            pass
    return np.einsum("nkm,nm->nk", np.linalg.pinv(A, rcond=1e-12), b)


@dataclass(frozen=True)
class PositionResult:
    """Positions solving Φ(q, t) = 0 per frame: q (n, n_q), Newton iterations (n,), final max|Φ| (n,)."""

    q: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray


def solve_positions(cs: ConstraintSet, q_guess: np.ndarray, values: dict, time: np.ndarray, tol: float = 1e-10,
                    max_iter: int = 25) -> PositionResult:
    """The position analysis (Eq. 3.8): Newton–Raphson on Φ(q, t) = 0 for all frames at once,
    ``Φq Δq = −Φ`` by :func:`solve_linear`, from ``q_guess`` (n, n_q), until max|Φ| ≤ ``tol`` per frame.

    ``values``: the drivers' per-frame arrays (:func:`driver_values`) at ``time`` (n,) [s]. A frame that
    has not converged in ``max_iter`` iterations, or diverges, raises :class:`KinematicsError` naming its
    time and residual.
    """
    q = np.array(q_guess, float)
    n = q.shape[0]
    iterations = np.zeros(n, int)
    active = np.arange(n)
    res = np.abs(cs.phi(q, values)).max(axis=1) if cs.n_rows else np.zeros(n)
    for it in range(max_iter + 1):
        active = active[res[active] > tol] if len(active) else active
        if len(active) == 0:
            break
        if it == max_iter:
            k = active[0]
            raise KinematicsError(f"Newton-Raphson did not converge in {max_iter} iterations "
                                  f"(residual max|Phi| = {res[k]:.3e}, tolerance {tol:.1e})",
                                  item=f"frame at t = {time[k]:.6g} s",
                                  fix="check the drivers for an unreachable pose, or raise max_iter/tol")
        sub = _slice_values(values, active)
        J = cs.jacobian(q[active], sub)
        phi = cs.phi(q[active], sub)
        q[active] += solve_linear(J, -phi)
        iterations[active] += 1
        res[active] = np.abs(cs.phi(q[active], sub)).max(axis=1)
        bad = active[~np.isfinite(res[active])]
        if len(bad):
            raise KinematicsError("Newton-Raphson diverged (non-finite residual)",
                                  item=f"frame at t = {time[bad[0]]:.6g} s")
    return PositionResult(q, iterations, res)


def _fully_driven(cs: ConstraintSet) -> bool:
    m = cs.model
    angle = {d.joint for d in cs.drivers if isinstance(d, AngleDriver)}
    pose = {m.link_body(d.link) for d in cs.drivers if isinstance(d, PoseDriver)}
    if any(isinstance(d, PointDriver) for d in cs.drivers):
        return False
    if not set(m.moving_joints) <= angle:
        return False
    return m.floating_joint is None or m.joint(m.floating_joint).child_body in pose


def _forward_kinematics_guess(cs: ConstraintSet, values: dict, n: int) -> np.ndarray:
    """q (n, n_q) of the driven angles and base pose by exact forward kinematics (undriven angles 0)."""
    m = cs.model
    angles = {d.joint: values[d.name][0] for d in cs.drivers if isinstance(d, AngleDriver)}
    base = None
    if m.floating_joint:
        fb = m.joint(m.floating_joint).child_body
        for d in cs.drivers:
            if isinstance(d, PoseDriver) and m.link_body(d.link) == fb:
                T = np.linalg.inv(m.link_frame_in_body(d.link))
                p, R = values[d.name][0], values[d.name][1]
                base = (p + R @ T[:3, 3], R @ T[:3, :3])
    return m.q_from_joint_angles(angles, base, n_frames=n)


def _static(values: dict) -> bool:
    """Whether every driver holds the same values at every frame (a held posture)."""
    return all(np.array_equal(np.broadcast_to(a[:1], a.shape), a) for v in values.values() for a in v)


@with_limited_blas_threads
def solve_kinematics(cs: ConstraintSet, motion: DriverMotion, tol: float = 1e-10, max_iter: int = 25,
                     q_guess: np.ndarray | None = None, chunk: int = 2000) -> KinematicsResult:
    """Positions, velocities and accelerations for every frame of ``motion`` (Eq. 3.7–3.14)."""
    values = driver_values(cs, motion)
    time = np.asarray(motion.time, float)
    n = len(time)
    guess = _forward_kinematics_guess(cs, values, n) if q_guess is None else \
        np.broadcast_to(np.asarray(q_guess, float), (n, cs.n_q)).copy()
    q = np.empty((n, cs.n_q))
    qd = np.empty_like(q)
    qdd = np.empty_like(q)
    iters = np.zeros(n, int)
    res = np.zeros(n)

    def analyse(frames: slice, q_start: np.ndarray):
        sub = _slice_values(values, frames)
        positions = solve_positions(cs, q_start, sub, time[frames], tol, max_iter)
        q[frames], iters[frames], res[frames] = positions.q, positions.iterations, positions.residual
        J = cs.jacobian(q[frames], sub)
        qd[frames] = solve_linear(J, cs.nu(q[frames], sub))                  # Φq q̇ = ν
        qdd[frames] = solve_linear(J, cs.gamma(q[frames], qd[frames], sub))  # Φq q̈ = γ

    if n > 1 and (q_guess is None or np.ndim(q_guess) < 2) and _static(values):
        analyse(slice(0, 1), guess[:1])          # a held posture: every frame is the first
        for a in (q, qd, qdd, iters, res):
            a[1:] = a[0]
    elif q_guess is not None and np.ndim(q_guess) == 2 or _fully_driven(cs):
        for s in range(0, n, chunk):
            analyse(slice(s, min(n, s + chunk)), guess[s:s + chunk])
    else:
        for k in range(n):
            dt = time[k] - time[k - 1] if k else 0.0
            start = guess[:1] if k == 0 else q[k - 1:k] + dt * qd[k - 1:k] + 0.5 * dt * dt * qdd[k - 1:k]
            analyse(slice(k, k + 1), start)
    return KinematicsResult(time, q, qd, qdd, iters, res, values)
