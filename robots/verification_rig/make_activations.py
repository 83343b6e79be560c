"""Writes activations.act, the activation pattern of the verification rig (see README.md).

The pattern is designed backwards: choose a smooth hinge motion θ(t) (rest at θ0, a slow
swing to θ1 that stretches mX, a fast swing back that shortens it, rest at θ0 again), take the
joint torque that motion needs from Pinocchio's RNEA (gravity included), and solve the one
hinge equation  τ = r_X (F_PE,X + 1·F̂_X) + r_Y (F_PE,Y + a_Y F̂_Y)  for a_Y at each sample
(mX at a = 1). The forward study then starts from the same state and integrates the motion
that this table produces; it is not told θ(t).

    python robots/verification_rig/make_activations.py      # rewrites activations.act
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
THETA0, THETA1 = 1.7, 0.85        # rest and most extended hinge angles [rad]
T_REST, T_STRETCH, T_RETURN = 0.1, 0.7, 0.27   # rest before, mX eccentric swing, concentric swing [s]
T_END, STEP = 1.4, 0.002          # table length and sample step [s]
GRAVITY = (0.0, 0.0, -9.81)


def _smoothstep(x, order=0):
    """s(x) = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷ on [0, 1] (zero 1st–3rd derivatives at both ends)."""
    inside = (x > 0) & (x < 1)
    x = np.clip(x, 0.0, 1.0)
    if order == 0:
        return 35 * x**4 - 84 * x**5 + 70 * x**6 - 20 * x**7
    if order == 1:
        return np.where(inside, 140 * x**3 - 420 * x**4 + 420 * x**5 - 140 * x**6, 0.0)
    return np.where(inside, 420 * x**2 - 1680 * x**3 + 2100 * x**4 - 840 * x**5, 0.0)


def design_motion(t):
    """θ, θ̇, θ̈ of the designed motion [rad, rad/s, rad/s²] at times ``t``."""
    A = THETA1 - THETA0
    x1, x2 = (t - T_REST) / T_STRETCH, (t - T_REST - T_STRETCH) / T_RETURN
    th = THETA0 + A * (_smoothstep(x1) - _smoothstep(x2))
    thd = A * (_smoothstep(x1, 1) / T_STRETCH - _smoothstep(x2, 1) / T_RETURN)
    thdd = A * (_smoothstep(x1, 2) / T_STRETCH**2 - _smoothstep(x2, 2) / T_RETURN**2)
    return th, thd, thdd


def design_activations(t):
    """(a_X, a_Y) (n,) each: mX fully active, a_Y from the hinge equation along design_motion."""
    import pinocchio as pin

    from muscles.hill import muscle_arrays
    from pipeline.multibody.natural_coordinates import load_model
    from pipeline.musculoskeletal.fibers import fiber_state
    from pipeline.musculoskeletal.muscle_set import load_muscle_set
    from pipeline.musculoskeletal.paths import MusclePaths

    model = load_model(HERE / "rig.urdf")
    muscles = load_muscle_set(HERE / "muscles.toml")
    paths = MusclePaths(model, muscles)
    arrays = muscle_arrays(muscles.parameters)
    th, thd, thdd = design_motion(t)
    pm = pin.buildModelFromUrdf(str(HERE / "rig.urdf"))
    pm.gravity.linear = np.asarray(GRAVITY)
    pd = pm.createData()
    tau = np.array([pin.rnea(pm, pd, np.array([a]), np.array([b]), np.array([c]))[0]
                    for a, b, c in zip(th, thd, thdd)])
    q = np.array([model.q_from_joint_angles({"hinge": a}) for a in th])
    qd = model.joint_tangent(q, "hinge") * thd[:, None]
    kin = paths.kinematics(q, qd)
    st = fiber_state(kin.length, kin.rate, kin.gradient, arrays)
    r = paths.moment_arms(q, "hinge", kin)
    x, y = muscles.names.index("mX"), muscles.names.index("mY")
    a_y = (tau - r[:, x] * (st.f_pe[:, x] + st.fhat_ce[:, x]) - r[:, y] * st.f_pe[:, y]) \
        / (r[:, y] * st.fhat_ce[:, y])
    if a_y.min() < 0 or a_y.max() > 1:
        raise SystemExit(f"a_Y leaves [0, 1]: [{a_y.min():.3f}, {a_y.max():.3f}]; change the design")
    return np.ones_like(a_y), a_y


def main() -> None:
    from pipeline.io.apollo import write_activations
    from pipeline.io.tables import Table

    t = np.round(np.arange(0.0, T_END + STEP / 2, STEP), 12)
    a_x, a_y = design_activations(t)
    write_activations(HERE / "activations.act", Table({"time": t, "mX": a_x, "mY": a_y}), ["mX", "mY"])
    print(f"activations.act: {len(t)} rows, a_Y in [{a_y.min():.4f}, {a_y.max():.4f}], a_Y(0) = {a_y[0]:.6f}")


if __name__ == "__main__":
    main()
