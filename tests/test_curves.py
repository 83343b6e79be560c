"""The curves of `inspect` (pipeline/musculoskeletal/curves.py): moment arms are −∂Lp/∂θ, the torque
capacity is the product of the plotted force and moment arm, the force is the set's model at full
activation, and each muscle crosses the joints its path spans."""

import math

import numpy as np
import pytest

from muscles import hill, thelen2003
from pipeline.inspection.figures import PANELS, curves_figure
from pipeline.inspection.limb import load_limb
from pipeline.inspection.tables import curves_table
from pipeline.io.tables import read_table, write_csv
from pipeline.musculoskeletal.curves import CONTINUOUS_RANGE, crossings, joint_curves, joint_range, sweep
from tests.conftest import ROBOTS

H = 1e-6
"""[rad] the step of the central differences: their truncation error (h² L'''/6) is below 1e-12 m and
their rounding error (1e-16 · L / h) about 1e-10 m for paths under a metre (the largest difference
seen on the shipped limbs: 2.2e-10 m)."""


def _switches(limb, joint) -> list[float]:
    """The angles [rad] of ``joint`` where a conditional point appears or goes, or a moving point's
    table has a knot (where Lp has a kink or a jump)."""
    out = []
    for m in limb.muscle_set.muscles:
        for p in m.path:
            if p.active is not None and p.active[0] == joint:
                out += [p.active[1], p.active[2]]
            if p.moving is not None and p.moving[0] == joint:
                out += list(p.moving[1])
    return out


@pytest.mark.parametrize("limb_name, joint, pose", [
    ("upper_limb", "elbow", {}),
    ("lower_limb", "knee_angle_r", {"hip_flexion_r": 0.3, "ankle_angle_r": -0.2}),   # coupled, moving, conditional
    ("lower_limb", "hip_flexion_r", {"knee_angle_r": -0.8}),
    ("lower_limb", "ankle_angle_r", {"knee_angle_r": -0.4}),
    ("arm26", "r_shoulder_elev", {"r_elbow_flex": 1.0}),                                  # a thelen2003 set
    ("two_link_guide", "shoulder", {"elbow": 1.2}),
])
def test_moment_arms_equal_minus_the_derivative_of_the_path_length(limb_name, joint, pose):
    limb = load_limb(ROBOTS / limb_name)
    lo, hi = joint_range(limb.model, joint)
    angles = sweep(lo + 2 * H, hi - 2 * H, math.radians(2.0))
    switches = np.array(_switches(limb, joint) or [np.inf])
    angles = angles[np.abs(angles[:, None] - switches[None]).min(axis=1) > 2 * H]
    curves = joint_curves(limb.paths, joint, angles, pose)
    ahead = joint_curves(limb.paths, joint, angles + H, pose, list(curves.muscles)).path_length
    behind = joint_curves(limb.paths, joint, angles - H, pose, list(curves.muscles)).path_length
    assert curves.muscles
    np.testing.assert_allclose(curves.moment_arm, -(ahead - behind) / (2 * H), rtol=0, atol=1e-9)


@pytest.mark.parametrize("limb_name, joint", [("upper_limb", "elbow"), ("lower_limb", "knee_angle_r"),
                                              ("arm26", "r_elbow_flex")])
def test_the_torque_capacity_panel_is_the_force_panel_times_the_moment_arm_panel(limb_name, joint, tmp_path):
    limb = load_limb(ROBOTS / limb_name)
    curves = joint_curves(limb.paths, joint, sweep(*joint_range(limb.model, joint), math.radians(1.0)))
    write_csv(tmp_path / "curves.csv", curves_table(curves, "t"))
    fig = curves_figure(read_table(tmp_path / "curves.csv"), joint, "t")      # drawn from the written table
    drawn = {}
    for ax, (quantity, _) in zip(fig.axes, PANELS, strict=True):
        drawn[quantity] = {line.get_label(): line.get_ydata() for line in ax.get_lines() if line.get_label()
                           in curves.muscles}
    for m in curves.muscles:
        np.testing.assert_allclose(drawn["torque_capacity"][m], drawn["force_capacity"][m] * drawn["moment_arm"][m],
                                   rtol=1e-14, atol=0)
    np.testing.assert_array_equal(np.array([drawn["moment_arm"][m] for m in curves.muscles]).T, curves.moment_arm)


def test_the_force_capacity_is_the_thesis_force_length_curve_at_full_activation():
    """Isometric and fresh: F̂_CE = F_L(L) F_V(0)/F0 = F_L(L) (Eq. 2.7, 2.9), L = (Lp − LT)/cos α."""
    limb = load_limb(ROBOTS / "upper_limb")
    curves = joint_curves(limb.paths, "elbow", sweep(*joint_range(limb.model, "elbow"), math.radians(1.0)))
    p = {m.name: m.parameters for m in limb.muscle_set.muscles}
    for k, m in enumerate(curves.muscles):
        L = (curves.path_length[:, k] - p[m].tendon_length) / math.cos(p[m].pennation)
        expected = hill.force_length(L, p[m].L0, p[m].F0) * math.cos(p[m].pennation)
        np.testing.assert_allclose(curves.force_capacity[:, k], expected, rtol=1e-13, atol=1e-12)


def test_the_force_capacity_of_a_thelen2003_set_is_thelens_gaussian_along_the_tendon():
    """F0 f_L(L/L0) cos α with the fixed-width pennation L = √(h² + (Lp − LT)²), sin α = h/L."""
    limb = load_limb(ROBOTS / "arm26")
    curves = joint_curves(limb.paths, "r_elbow_flex", sweep(*joint_range(limb.model, "r_elbow_flex"), 0.02))
    for k, m in enumerate(curves.muscles):
        p, t = limb.muscle_set[m].parameters, limb.muscle_set[m].thelen2003
        h = p.L0 * math.sin(p.pennation)
        L = np.hypot(h, curves.path_length[:, k] - p.tendon_length)
        expected = p.F0 * thelen2003.active_force_length(L / p.L0, t.KshapeActive) * np.sqrt(1 - (h / L) ** 2)
        np.testing.assert_allclose(curves.force_capacity[:, k], expected, rtol=1e-12)


def test_each_muscle_crosses_the_joints_between_its_origin_and_insertion():
    crossed = crossings(load_limb(ROBOTS / "lower_limb").paths)
    hip = ("hip_flexion_r", "hip_adduction_r", "hip_rotation_r")
    assert crossed["bifemlh_r"] == hip + ("knee_angle_r",)          # pelvis to tibia
    assert crossed["bifemsh_r"] == ("knee_angle_r",)                # femur to tibia
    assert crossed["rect_fem_r"] == hip + ("knee_angle_r",)
    assert crossed["med_gas_r"] == ("knee_angle_r", "ankle_angle_r")
    assert crossed["soleus_r"] == ("ankle_angle_r",)
    upper = crossings(load_limb(ROBOTS / "upper_limb").paths)       # the shoulder is welded: only the elbow
    assert set(upper.values()) == {("elbow",)}


def test_a_continuous_joint_is_swept_over_a_whole_turn(tmp_path):
    urdf = (ROBOTS / "two_link_guide" / "two_link.urdf").read_text()
    start = urdf.index('<joint name="elbow" type="revolute">')
    urdf = urdf[:start] + urdf[start:].replace('type="revolute"', 'type="continuous"', 1)
    (tmp_path / "two_link.urdf").write_text(urdf)
    limb = load_limb(urdf=tmp_path / "two_link.urdf")
    assert joint_range(limb.model, "elbow") == CONTINUOUS_RANGE
    assert sweep(*CONTINUOUS_RANGE, math.radians(1.0)).tolist() == pytest.approx(np.radians(np.arange(-180, 181)))
