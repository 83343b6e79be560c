"""Muscle parameter validation: every bad number named with its muscle, field and range."""

import math

import pytest

from muscles.parameters import SPECIFIC_TENSION, FiberType, MuscleParameters, ParameterError

S = FiberType("S", 0.5, 0.01, 0.002, 10, 10)
FR = FiberType("FR", 0.5, 0.05, 0.01, 10, 10)


@pytest.mark.parametrize("field, value, words", [
    ("F0", -300.0, "must be > 0 [N]"),
    ("F0", math.nan, "must be > 0 [N]"),
    ("L0", 0.0, "must be > 0 [m]"),
    ("tendon_length", -0.01, "must be >= 0 [m]"),
    ("pennation", math.pi / 2, "must lie in [0, pi/2) [rad]"),
    ("Ldot0", -1.0, "must be > 0 [m/s]"),
    ("a_max", 1.5, "must lie in [0, 1]"),
])
def test_bad_number_names_muscle_field_and_range(field, value, words):
    kwargs = dict(name="BIClong", F0=624.3, L0=0.1157, tendon_length=0.2723)
    kwargs[field] = value
    with pytest.raises(ParameterError) as err:
        MuscleParameters(**kwargs)
    assert err.value.muscle == "BIClong" and err.value.field == field
    assert str(err.value).startswith(f"muscle 'BIClong': {field} = ")
    assert words in str(err.value)


@pytest.mark.parametrize("field, value", [("F0", "624.3"), ("L0", None), ("pennation", True), ("Ldot0", [1.2])])
def test_a_field_that_is_not_a_number_names_muscle_and_field(field, value):
    kwargs = dict(name="BIClong", F0=624.3, L0=0.1157, tendon_length=0.2723)
    kwargs[field] = value
    with pytest.raises(ParameterError, match=rf"muscle 'BIClong': {field} = .* must be a number"):
        MuscleParameters(**kwargs)


def test_a_min_above_a_max_is_refused():
    with pytest.raises(ParameterError, match="a_min = 0.8 must not exceed a_max = 0.5"):
        MuscleParameters("m", 100.0, 0.1, 0.0, a_min=0.8, a_max=0.5)


def test_fiber_shares_must_sum_to_one():
    with pytest.raises(ParameterError, match=r"fiber_types.share = 0.75 \(sum of shares\) must be 1"):
        MuscleParameters("m", 100.0, 0.1, 0.0, fiber_types=(S, FiberType("FR", 0.25, 0.05, 0.01, 10, 10)))


@pytest.mark.parametrize("rate", ["F", "R", "LD", "LR"])
def test_negative_fiber_rate_names_the_type(rate):
    values = dict(name="FF", share=1.0, F=0.1, R=0.02, LD=10.0, LR=10.0)
    values[rate] = -1.0
    with pytest.raises(ParameterError, match=rf"fiber_type\[FF\]\.{rate} = -1.0 must be >= 0 \[1/s\]"):
        MuscleParameters("m", 100.0, 0.1, 0.0, fiber_types=(FiberType(**values),))


def test_defaults_and_derived_values():
    m = MuscleParameters("m", 313.9, 0.2, 0.1, fiber_types=[S, FR])
    assert m.Ldot0 == pytest.approx(2.0)                    # 10·L0 per second
    assert m.pcsa == pytest.approx(313.9 / SPECIFIC_TENSION)
    assert m.pcsa == pytest.approx(10e-4)                   # 313.9 N at 31.39 N/cm² is 10 cm²
    assert isinstance(m.fiber_types, tuple) and m.fatigable
    assert not MuscleParameters("p", 1.0, 0.1, 0.0).fatigable
