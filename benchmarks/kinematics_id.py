"""Kinematics + inverse dynamics over 10,000 frames on the upper limb and the leg, against
pinocchio.rnea on the same frames (same joint motion, gravity), alternated, best of ``--repeat``.
Prints `name: value` lines.

    python benchmarks/kinematics_id.py [--frames 10000] [--repeat 3]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))    # this checkout's code, not an installed one

from pipeline.multibody.constraints import AngleDriver, ConstraintSet  # noqa: E402
from pipeline.multibody.inverse_dynamics import inverse_dynamics  # noqa: E402
from pipeline.multibody.kinematics import DriverMotion, solve_kinematics  # noqa: E402
from pipeline.multibody.natural_coordinates import load_model  # noqa: E402
from pipeline.multibody.pinocchio_bridge import PinocchioBridge  # noqa: E402

N = 10_000


def run(name: str, urdf: Path, N: int = N, repeat: int = 3) -> None:
    model = load_model(urdf)
    bridge = PinocchioBridge(model)
    pm, pd = bridge.pin_model, bridge.pin_data
    t = np.linspace(0.0, 10.0, N)
    angles = {j: (0.5 * np.sin((1 + k) * t), 0.5 * (1 + k) * np.cos((1 + k) * t),
                  -0.5 * (1 + k) ** 2 * np.sin((1 + k) * t)) for k, j in enumerate(model.moving_joints)}
    cs = ConstraintSet(model, [AngleDriver(j) for j in model.moving_joints])
    Q = np.tile(pin.neutral(pm), (N, 1))
    V, A = np.zeros((N, pm.nv)), np.zeros((N, pm.nv))
    for j, (th, thd, thdd) in angles.items():
        iq, iv = bridge.joint_index(j)
        if pm.joints[pm.getJointId(j)].nq == 2:
            Q[:, iq], Q[:, iq + 1] = np.cos(th), np.sin(th)
        else:
            Q[:, iq] = th
        V[:, iv], A[:, iv] = thd, thdd
    best = {"kinematics": np.inf, "ours": np.inf, "rnea": np.inf}
    for _ in range(repeat):     # alternated, best of each: the machine's load varies from moment to moment
        t0 = time.perf_counter()
        kin = solve_kinematics(cs, DriverMotion(t, angles=angles))
        mid = time.perf_counter()
        res = inverse_dynamics(cs, kin)
        end = time.perf_counter()
        tau = np.array([pin.rnea(pm, pd, Q[k], V[k], A[k]) for k in range(N)])
        ref = time.perf_counter() - end
        for key, dt in (("kinematics", mid - t0), ("ours", end - t0), ("rnea", ref)):
            best[key] = min(best[key], dt)
    err = max(np.abs(res.joint_torques[j] - tau[:, bridge.joint_index(j)[1]]).max() for j in model.moving_joints)
    print(f"{name}.n_q: {model.n_q}")
    print(f"{name}.frames: {N}")
    print(f"{name}.kinematics_s: {best['kinematics']:.3f}")
    print(f"{name}.inverse_dynamics_s: {best['ours'] - best['kinematics']:.3f}")
    print(f"{name}.kinematics_id_fps: {N / best['ours']:.0f}")
    print(f"{name}.pinocchio_rnea_fps: {N / best['rnea']:.0f}")
    print(f"{name}.ratio_to_rnea: {best['ours'] / best['rnea']:.2f}")
    print(f"{name}.max_torque_error_Nm: {err:.3e}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--frames", type=int, default=N, help="frames per limb")
    parser.add_argument("--repeat", type=int, default=3, help="alternated runs of ours and rnea (best of each)")
    args = parser.parse_args()
    run("upper_limb", ROOT / "robots/upper_limb/upper_limb.urdf", args.frames, args.repeat)
    run("leg", ROOT / "tests/data/leg.urdf", args.frames, args.repeat)
