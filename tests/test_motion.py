"""pipeline.io.motion and pipeline.io.signals: units, filters (gain at the cutoff), OpenSim's filtering, derivatives."""

import numpy as np
import pytest
from scipy import signal

from pipeline.errors import InputError
from pipeline.io.motion import MeasuredMotion, load_motion
from pipeline.io.signals import lowpass, minus3db_frequency, opensim_lowpass, opensim_pad
from pipeline.io.tables import Table, read_table, write_csv
from tests.conftest import GAIT2392, OPENSIM_EXPECTED

IK = GAIT2392 / "subject01_walk1_ik.mot"


def _amplitude(t, y, f):
    """Least-squares amplitude of the f-Hz sinusoid in y(t)."""
    basis = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)])
    coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
    return float(np.hypot(*coef))


def _gain(filter_, f, fs=100.0, seconds=20.0):
    t = np.arange(0.0, seconds, 1 / fs)
    tt, y = filter_(t, np.sin(2 * np.pi * f * t))
    keep = (tt > 0.25 * seconds) & (tt < 0.75 * seconds)  # away from the ends
    return _amplitude(tt[keep], y[keep], f)


def _butterworth(t, x):
    return t, lowpass(t, x, 6.0, 4)


def test_in_degrees_converts_rotations_like_opensim_and_keeps_translations():
    motion = load_motion(IK)
    raw = read_table(IK)
    assert motion.translations == {"pelvis_tx", "pelvis_ty", "pelvis_tz"}
    np.testing.assert_array_equal(motion.values[:, motion.index("pelvis_ty")], raw["pelvis_ty"])
    # OpenSim's own degree -> radian conversion of the same file
    paths = read_table(OPENSIM_EXPECTED / "gait2392_right_leg_paths.csv")
    for c in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r"):
        np.testing.assert_allclose(motion.values[:, motion.index(c)], paths[c + "_rad"], rtol=0, atol=1e-12)


def test_explicit_translation_list_overrides_the_naming_convention():
    motion = load_motion(IK, ["pelvis_tilt", "pelvis_tx"], translations=["pelvis_tilt"])
    raw = read_table(IK)
    np.testing.assert_array_equal(motion.values[:, 0], raw["pelvis_tilt"])
    np.testing.assert_allclose(motion.values[:, 1], np.deg2rad(raw["pelvis_tx"]))


def test_csv_columns_in_degrees_are_converted(tmp_path):
    t = np.linspace(0, 1, 11)
    write_csv(tmp_path / "m.csv", Table({"time": t, "elbow": 90 * t, "shoulder": t},
                                        {"time": "s", "elbow": "deg", "shoulder": "rad"}))
    motion = load_motion(tmp_path / "m.csv")
    np.testing.assert_allclose(motion.values[:, 0], np.pi / 2 * t)
    np.testing.assert_array_equal(motion.values[:, 1], t)


def test_storage_silent_about_degrees_is_refused(tmp_path):
    rows = "\n".join(f"{0.1 * k}\t{k}" for k in range(8))
    (tmp_path / "q.mot").write_text(f"q\nnRows=8\nnColumns=2\nendheader\ntime\tknee\n{rows}\n")
    with pytest.raises(InputError, match="inDegrees"):
        load_motion(tmp_path / "q.mot")
    assert load_motion(tmp_path / "q.mot", in_degrees=False).values[7, 0] == 7.0


def test_missing_coordinate_names_near_matches():
    with pytest.raises(InputError) as err:
        load_motion(IK, ["hip_flexion"])
    assert "hip_flexion_r" in str(err.value)


def test_zero_lag_butterworth_passes_half_amplitude_at_the_cutoff():
    assert _gain(_butterworth, 6.0) == pytest.approx(0.5, abs=2e-3)


def test_zero_lag_butterworth_minus_3db_point_is_0_80_of_the_cutoff():
    f3 = minus3db_frequency(6.0, 4, 100.0)
    assert f3 / 6.0 == pytest.approx((np.sqrt(2) - 1) ** 0.25, abs=0.01)  # analog limit 0.802
    assert _gain(_butterworth, f3) == pytest.approx(1 / np.sqrt(2), abs=2e-3)


def test_zero_lag_butterworth_passband_and_stopband():
    # |H| = 1 / (1 + (w/wc)^4) for the 4th-order zero-lag filter (pre-warped frequencies)
    for f in (1.0, 15.0):
        ratio = np.tan(np.pi * f / 100) / np.tan(np.pi * 6 / 100)
        assert _gain(_butterworth, f) == pytest.approx(1 / (1 + ratio ** 4), abs=2e-3)


def test_zero_lag_filter_has_no_lag():
    t = np.arange(0, 10, 0.01)
    y = lowpass(t, np.sin(2 * np.pi * 2 * t), 6.0)
    basis = np.column_stack([np.sin(2 * np.pi * 2 * t), np.cos(2 * np.pi * 2 * t)])[200:800]
    s, c = np.linalg.lstsq(basis, y[200:800], rcond=None)[0]
    assert abs(np.arctan2(c, s)) < 1e-3  # phase [rad]


def test_lowpass_refuses_non_uniform_samples():
    t = np.cumsum(np.r_[0, np.full(20, 0.01), 0.05, np.full(20, 0.01)])
    with pytest.raises(InputError, match="not uniform"):
        lowpass(t, np.sin(t))


def test_lowpass_refuses_cutoff_above_nyquist():
    t = np.arange(0, 1, 0.01)
    with pytest.raises(InputError, match="half the sampling rate"):
        lowpass(t, np.sin(t), 60.0)


def opensim_iir_coefficients(cutoff_hz, dt):
    """OpenSim's Signal::LowpassIIR: 3rd-order Butterworth, bilinear transform pre-warped at the cutoff,
    ``w = tan(π fc dt)``, ``H(z) = w³(1 + z⁻¹)³ / D``."""
    w = np.tan(np.pi * cutoff_hz * dt)
    d = (w + 1) * (w * w + w + 1)
    b = w ** 3 / d * np.array([1.0, 3.0, 3.0, 1.0])
    a = np.array([1.0, (3 * w ** 3 + 2 * w * w - 2 * w - 3) / d,
                  (3 * w ** 3 - 2 * w * w - 2 * w + 3) / d, (w - 1) * (w * w - w + 1) / d])
    return b, a


def test_opensim_iir_is_scipy_third_order_butterworth():
    b, a = opensim_iir_coefficients(6.0, 1 / 60)
    b_ref, a_ref = signal.butter(3, 6.0 / 30.0)
    np.testing.assert_allclose(b, b_ref, rtol=1e-12)
    np.testing.assert_allclose(a, a_ref, rtol=1e-12, atol=1e-15)


def test_opensim_filter_halves_the_cutoff_and_passes_1_over_root2_at_0_86_fc():
    def filt(t, x):
        return opensim_lowpass(t, x, 6.0)
    assert _gain(filt, 6.0) == pytest.approx(0.5, abs=2e-3)
    f3 = minus3db_frequency(6.0, 6, 100.0)
    assert f3 / 6.0 == pytest.approx((np.sqrt(2) - 1) ** (1 / 6), abs=0.01)  # analog limit 0.863
    assert _gain(filt, f3) == pytest.approx(1 / np.sqrt(2), abs=2e-3)


def test_opensim_pad_reflects_and_negates_keeping_value_and_slope():
    t = np.linspace(0, 1, 11)
    x = t ** 2
    tp, xp = opensim_pad(t, x, 5)
    np.testing.assert_allclose(np.diff(tp), 0.1)  # the time axis continues on the same step
    assert xp[5] == x[0] and xp[4] == pytest.approx(2 * x[0] - x[1])
    assert xp[-1] == pytest.approx(2 * x[-1] - x[-6])


def test_opensim_filtering_reproduces_the_reference_inverse_dynamics_frames():
    # OpenSim resamples the padded IK on its smallest (rounded) time step; the ID frames sit on that grid.
    motion = load_motion(IK).filtered(6.0, method="opensim")
    reference = read_table(OPENSIM_EXPECTED / "gait2392_walk1_inverse_dynamics.csv")["time"]
    times = motion.opensim_times(0.4, 1.6)
    assert len(times) == len(reference)
    np.testing.assert_allclose(times, reference, rtol=0, atol=1e-8)  # the CSV prints 8 decimals
    assert motion.data_range == (0.5, 4.0) and motion.time[0] == pytest.approx(-1.25)


def test_sampled_derivatives_of_a_sine_match_the_analytic_ones():
    t = np.arange(0.0, 2.0 + 1e-12, 0.01)
    w = 2 * np.pi * 1.5
    motion = MeasuredMotion(t, np.column_stack([np.sin(w * t), 0.2 * t ** 2]), ("a", "b"))
    ts = np.linspace(0.2, 1.8, 57)  # between samples, away from the natural ends
    q, qd, qdd = motion.sample(ts)
    np.testing.assert_allclose(q[:, 0], np.sin(w * ts), atol=1e-9)
    np.testing.assert_allclose(qd[:, 0], w * np.cos(w * ts), atol=1e-6 * w)
    np.testing.assert_allclose(qdd[:, 0], -w * w * np.sin(w * ts), atol=1e-4 * w * w)
    np.testing.assert_allclose(qdd[:, 1], 0.4, atol=1e-9)  # a quadratic is reproduced exactly


def test_filtered_derivatives_scale_with_the_filter_gain():
    t = np.arange(0.0, 10.0, 0.01)
    w = 2 * np.pi * 2.0
    motion = MeasuredMotion(t, np.sin(w * t), ("q",)).filtered(6.0)
    gain = 1 / (1 + (np.tan(np.pi * 2 / 100) / np.tan(np.pi * 6 / 100)) ** 4)
    ts = np.linspace(2.0, 8.0, 301)
    _, qd, qdd = motion.sample(ts)
    assert _amplitude(ts, qd[:, 0], 2.0) == pytest.approx(gain * w, rel=1e-3)
    assert _amplitude(ts, qdd[:, 0], 2.0) == pytest.approx(gain * w * w, rel=1e-3)


def test_butterworth_filtering_resamples_non_uniform_time():
    t = np.sort(np.r_[np.arange(0, 5, 0.01), 2.505])
    motion = MeasuredMotion(t, np.sin(2 * np.pi * t), ("q",)).filtered(6.0)
    steps = np.diff(motion.time)
    assert steps.max() - steps.min() < 1e-12 and steps[0] == pytest.approx(0.01, rel=5e-3)
    q, _, _ = motion.sample([2.505])
    assert q[0, 0] == pytest.approx(np.sin(2 * np.pi * 2.505), abs=2e-3)


def test_non_finite_value_names_the_coordinate_and_time():
    values = np.zeros((11, 2))
    values[4, 1] = np.inf
    with pytest.raises(InputError, match=r"column 'b': inf at time 0.4 s"):
        MeasuredMotion(np.linspace(0, 1, 11), values, ("a", "b"))


def test_sampling_outside_the_motion_is_refused():
    motion = MeasuredMotion(np.linspace(0, 1, 11), np.zeros(11), ("q",))
    with pytest.raises(InputError, match="outside"):
        motion.sample([1.5])


def test_sample_orders_columns_as_asked():
    motion = load_motion(IK, ["knee_angle_r", "hip_flexion_r"])
    q, _, _ = motion.sample([1.0], ["hip_flexion_r", "knee_angle_r"])
    q_all, _, _ = motion.sample([1.0])
    np.testing.assert_array_equal(q[0], q_all[0, ::-1])
