"""Millard2012 muscle sets (``model = "millard2012"``): the TOML table, its refusals, and how the muscles enter the
frame problem (OpenSim's static-optimisation semantics)."""

import math
import tomllib

import numpy as np
import pytest

from muscles import millard2012 as mi
from muscles.hill import muscle_arrays
from pipeline.errors import InputError
from pipeline.io.muscle_set_toml import muscle_set_toml
from pipeline.musculoskeletal.activation_dynamics import muscle_set_dynamics
from pipeline.musculoskeletal.fibers import fiber_state
from pipeline.musculoskeletal.muscle_set import muscle_set_from_dict


def _muscle(**over):
    m = {"name": "m1", "F0": 800.0, "L0": 0.1, "tendon_length": 0.2, "pennation": 0.3,
         "path": [{"link": "a", "xyz": [0, 0, 0]}, {"link": "b", "xyz": [0, 0, 0.3]}]}
    m.update(over)
    return m


def _set(**over):
    data = {"model": "millard2012", "muscle": [_muscle()]}
    data.update(over)
    return muscle_set_from_dict(data, "set.toml")


def test_a_muscle_without_a_millard2012_table_has_opensims_defaults():
    s = _set()
    assert s["m1"].millard2012 == mi.Millard2012Parameters()
    arrays = s.millard2012_arrays()
    assert arrays.minimum_activation.tolist() == [0.01]
    assert arrays.curves[0].active_force_length.value(0.3) == 0.0      # damped: OpenSim's floor 0


def test_a_curve_sub_table_updates_the_defaults_one_key_at_a_time():
    s = _set(defaults={"millard2012": {"fiber_damping": 0.0, "ignore_tendon_compliance": True,
                                       "FiberForceLengthCurve": {"strain_at_one_norm_force": 0.6}}},
             muscle=[_muscle(millard2012={"FiberForceLengthCurve": {"strain_at_zero_force": 0.05}})])
    p = s["m1"].millard2012
    assert (p.fiber_damping, p.ignore_tendon_compliance) == (0.0, True)
    assert dict(p.FiberForceLengthCurve) == {"strain_at_zero_force": 0.05, "strain_at_one_norm_force": 0.6}
    passive = s.millard2012_arrays().curves[0].fiber_force_length
    assert passive.domain == pytest.approx((1.05, 1.6), abs=1e-15)


def test_the_set_survives_a_write_and_read_back():
    s = _set(muscle=[_muscle(millard2012={"minimum_activation": 0.02,
                                          "ActiveForceLengthCurve": {"max_norm_active_fiber_length": 1.7}})])
    again = muscle_set_from_dict(tomllib.loads(muscle_set_toml(s)), "again.toml")
    assert again.model == "millard2012"
    assert again["m1"].millard2012 == s["m1"].millard2012


@pytest.mark.parametrize("table, words", [
    ({"fiber_damping": -1.0}, "millard2012.fiber_damping = -1.0 must be >= 0"),
    ({"ForceVelocityCurve": {"isometric_slope": 0.5}}, "millard2012.ForceVelocityCurve.isometric_slope"),
    ({"ForceVelocityCurve": {"slope": 0.5}}, "unknown field 'slope'"),
    ({"TendonForceLengthCurve": 0.049}, "TendonForceLengthCurve must be a table"),
    ({"fibre_damping": 0.1}, "unknown field 'fibre_damping'"),
    ({"ignore_tendon_compliance": 1}, "ignore_tendon_compliance must be true or false"),
])
def test_a_bad_millard2012_value_is_refused_naming_file_muscle_and_property(table, words):
    with pytest.raises(InputError) as err:
        _set(muscle=[_muscle(millard2012=table)])
    assert "set.toml" in str(err.value) and "m1" in str(err.value) and words in str(err.value)


def test_millard2012_properties_in_another_set_are_refused():
    with pytest.raises(InputError, match="model is 'thelen2003'"):
        muscle_set_from_dict({"model": "thelen2003", "muscle": [_muscle(millard2012={})]}, "set.toml")


def test_opensim_semantics_puts_opensims_rigid_tendon_force_into_the_frame_problem():
    s = _set()
    arrays = s.millard2012_arrays()
    path_length = np.array([[0.29], [0.25], [0.33]])
    path_rate = np.array([[0.0], [-0.3], [0.6]])
    gradient = np.ones((3, 1, 1))
    state = fiber_state(path_length, path_rate, gradient, muscle_arrays(s.parameters), True,
                        millard=arrays, semantics="opensim")
    expected = arrays.opensim_active_force_along_tendon(path_length, path_rate)
    assert state.fhat_ce * state.transmission == pytest.approx(expected, rel=1e-15)
    assert np.all(state.f_pe == 0.0)
    thesis = fiber_state(path_length, path_rate, gradient, muscle_arrays(s.parameters), True, millard=arrays)
    assert thesis.transmission == pytest.approx(np.cos(arrays.pennation_angle(thesis.length)), rel=1e-15)
    assert thesis.f_pe == pytest.approx(arrays.passive_force(thesis.length), rel=1e-15)


def test_activation_dynamics_are_opensims_first_order_model_with_each_muscles_constants():
    s = _set(muscle=[_muscle(millard2012={"activation_time_constant": 0.02, "deactivation_time_constant": 0.06})])
    dynamics = muscle_set_dynamics(s)
    assert dynamics.model == "thelen2003"
    assert (dynamics.tau_rise.tolist(), dynamics.tau_fall.tolist(), dynamics.minimum_activation.tolist()) == \
        ([0.02], [0.06], [0.01])
    with pytest.raises(ValueError, match="millard2012 muscle set gives each muscle its own"):
        muscle_set_dynamics(s, tau_rise=0.01)


def test_the_maximum_pennation_angle_bounds_the_fiber_angle():
    s = _set(muscle=[_muscle(millard2012={"maximum_pennation_angle": 0.5})])
    arrays = s.millard2012_arrays()
    assert arrays.pennation_angle(np.array([0.03]))[0] == pytest.approx(0.5, abs=1e-15)
    assert math.isclose(arrays.minimum_fiber_length()[0], max(0.4441 * 0.1, 0.1 * math.sin(0.3) / math.sin(0.5)))
