"""The muscle-set TOML format: what it accepts and how it refuses bad input."""

import math
import tomllib

import pytest

from muscles.thelen2003 import Thelen2003Parameters
from pipeline.errors import InputError
from pipeline.io.muscle_set_toml import muscle_set_toml
from pipeline.musculoskeletal.muscle_set import (
    FORMAT,
    MUSCLE_TABLE,
    THELEN2003_TABLE,
    load_muscle_set,
    muscle_set_from_dict,
    with_reference,
)
from tests.conftest import REPO, ROBOTS


def _muscle(**over):
    m = {"name": "m1", "F0": 100.0, "L0": 0.1, "tendon_length": 0.2,
         "path": [{"link": "a", "xyz": [0, 0, 0]}, {"link": "b", "xyz": [0, 0, 0.3]}]}
    m.update(over)
    return m


def test_upper_limb_set_has_the_seven_muscles_of_table_4_4():
    s = load_muscle_set(ROBOTS / "upper_limb" / "muscles.toml")
    assert s.names == ["BIClong", "BICshort", "BRA", "BRD", "TRIlat", "TRIlong", "TRImed"]
    assert s["BRA"].parameters.F0 == pytest.approx(987.26)
    assert [len(m.path) for m in s.muscles] == [9, 6, 2, 3, 5, 5, 5]


def test_defaults_give_every_muscle_the_table_4_5_fatigue_type():
    s = load_muscle_set(ROBOTS / "upper_limb" / "muscles.toml")
    for m in s.muscles:
        (ft,) = m.parameters.fiber_types
        assert (ft.share, ft.F, ft.R, ft.LD, ft.LR) == (1.0, 0.01, 0.002, 10.0, 10.0)


def test_corrected_set_differs_only_in_trilat():
    printed = load_muscle_set(ROBOTS / "upper_limb" / "muscles.toml")
    corrected = load_muscle_set(ROBOTS / "upper_limb" / "muscles_corrected.toml")
    changed = [n for n in printed.names if printed[n] != corrected[n]]
    assert changed == ["TRIlat"]
    p = corrected["TRIlat"].parameters
    assert (p.F0, p.L0, p.tendon_length, p.pennation) == (624.3, 0.1138, 0.098, 0.157)


def test_max_contraction_velocity_defaults_to_ten_optimal_lengths_per_second():
    s = muscle_set_from_dict({"muscle": [_muscle()]})
    assert s["m1"].parameters.Ldot0 == pytest.approx(1.0)


def test_negative_f0_names_file_muscle_and_field():
    with pytest.raises(InputError) as err:
        muscle_set_from_dict({"muscle": [_muscle(F0=-5.0)]}, "set.toml")
    text = str(err.value)
    assert "set.toml" in text and "'m1'" in text and "F0" in text and "-5.0" in text


def test_a_path_of_one_point_is_refused():
    with pytest.raises(InputError, match="needs at least 2"):
        muscle_set_from_dict({"muscle": [_muscle(path=[{"link": "a", "xyz": [0, 0, 0]}])]})


def test_shares_that_do_not_sum_to_one_are_refused():
    types = [{"name": "S", "share": 0.5, "F": 0.01, "R": 0.002, "LD": 10, "LR": 10},
             {"name": "FF", "share": 0.3, "F": 0.1, "R": 0.02, "LD": 10, "LR": 10}]
    with pytest.raises(InputError, match="share"):
        muscle_set_from_dict({"muscle": [_muscle(fiber_types=types)]})


def test_a_duplicate_name_is_refused():
    with pytest.raises(InputError, match="defined twice"):
        muscle_set_from_dict({"muscle": [_muscle(), _muscle()]})


def test_moving_point_interpolates_in_its_joint_coordinate():
    p = _muscle(path=[{"link": "a", "xyz": [0, 0, 0]},
                      {"link": "b", "moving": {"joint": "knee", "q": [0.0, 1.0],
                                               "x": [0.0, 1.0], "y": [0.0, 0.0], "z": [2.0, 4.0]}}])
    point = muscle_set_from_dict({"muscle": [p]})["m1"].path[1]
    assert point.position({"knee": 0.25}).tolist() == pytest.approx([0.25, 0.0, 2.5])


def test_moving_point_with_slopes_is_the_cubic_through_values_and_slopes():
    """x(q) = q³ tabulated at q = 0, 1 with its slopes 0, 3 is q³ in between (cubic Hermite)."""
    p = _muscle(path=[{"link": "a", "xyz": [0, 0, 0]},
                      {"link": "b", "moving": {"joint": "knee", "q": [0.0, 1.0], "x": [0.0, 1.0], "y": [0.0, 0.0],
                                               "z": [2.0, 2.0], "dx": [0.0, 3.0], "dy": [0.0, 0.0],
                                               "dz": [0.0, 0.0]}}])
    point = muscle_set_from_dict({"muscle": [p]})["m1"].path[1]
    assert point.position({"knee": 0.5}).tolist() == pytest.approx([0.125, 0.0, 2.0], abs=1e-15)
    assert point.position({"knee": 1.5}).tolist() == pytest.approx([1.0, 0.0, 2.0])       # held beyond the table


@pytest.mark.parametrize("moving, message", [
    ({"dx": [0.0, 1.0], "dy": [0.0, 0.0], "dz": [0.0]}, "joint, q, x, y, z \\(and dx, dy, dz, if any\\) of equal"),
    ({"dx": [0.0, 1.0]}, "joint, q, x, y, z \\(and dx, dy, dz, if any\\) of equal length"),
    ({"dx": [0.0, 1.0, 2.0], "dy": [0.0, 0.0, 0.0], "dz": [0.0, 0.0, 0.0]}, "x, y, z \\(dx, dy, dz\\) of the same"),
    ({"slope_x": [0.0, 1.0]}, "moving: unknown field 'slope_x'"),
])
def test_a_moving_point_with_bad_slopes_is_refused(moving, message):
    table = {"joint": "knee", "q": [0.0, 1.0], "x": [0.0, 1.0], "y": [0.0, 0.0], "z": [2.0, 2.0]} | moving
    with pytest.raises(InputError, match="path point 2" + ".*" + message):
        muscle_set_from_dict({"muscle": [_muscle(path=[{"link": "a", "xyz": [0, 0, 0]},
                                                       {"link": "b", "moving": table}])]})


def test_a_misspelt_field_is_refused_not_ignored():
    with pytest.raises(InputError, match="'m1'.*unknown field 'FO'"):
        muscle_set_from_dict({"muscle": [_muscle(FO=100.0)]})
    point = {"link": "b", "xzy": [0, 0, 0.3]}
    with pytest.raises(InputError, match="path point 2: unknown field 'xzy'"):
        muscle_set_from_dict({"muscle": [_muscle(path=[{"link": "a", "xyz": [0, 0, 0]}, point])]})


@pytest.mark.parametrize("over, message", [
    ({"L0": float("inf")}, "L0 must be a finite number"),
    ({"path": [{"link": "a", "xyz": 3}, {"link": "b", "xyz": [0, 0, 0.3]}]}, "path point 1: xyz must be three"),
    ({"path": [{"link": "a", "xyz": [0, 0, float("nan")]}, {"link": "b", "xyz": [0, 0, 0.3]}]},
     "path point 1: xyz must be a finite number"),
    ({"fatigue": [1, 2]}, "fiber types must be a table or a list of tables"),
    ({"path": [{"link": "a", "xyz": [0, 0, 0]},
               {"link": "b", "moving": {"joint": "k", "q": [0.0, float("nan")], "x": [0, 0], "y": [0, 0],
                                        "z": [0, 1]}}]}, "path point 2: moving point has a NaN"),
])
def test_malformed_values_name_the_muscle_and_point(over, message):
    with pytest.raises(InputError, match=message):
        muscle_set_from_dict({"muscle": [_muscle(**over)]}, "set.toml")


def test_a_muscle_key_that_is_not_a_list_of_tables_is_refused():
    with pytest.raises(InputError, match="muscle: must be a list of tables"):
        muscle_set_from_dict({"muscle": 3})


# --------------------------------------------------------------------------- the muscle model


def test_a_set_has_the_thesis_model_unless_it_says_otherwise():
    s = muscle_set_from_dict({"muscle": [_muscle()]})
    assert s.model == "thesis" and s.muscles[0].thelen2003 is None and s.thelen2003_arrays() is None


def test_a_thelen2003_set_takes_opensims_defaults_for_what_it_omits():
    data = {"model": "thelen2003", "defaults": {"thelen2003": {"Flen": 1.8, "Af": 0.3}},
            "muscle": [_muscle(thelen2003={"Af": 0.2}), _muscle(name="m2")]}
    s = muscle_set_from_dict(data)
    assert s["m1"].thelen2003 == Thelen2003Parameters(Flen=1.8, Af=0.2)     # its own table over the defaults'
    assert s["m2"].thelen2003 == Thelen2003Parameters(Flen=1.8, Af=0.3)
    assert s.thelen2003_arrays().Af.tolist() == [0.2, 0.3]


@pytest.mark.parametrize("data, match", [
    ({"model": "hill", "muscle": [_muscle()]}, r"model: unknown muscle model 'hill' \(use \"thesis\" or"),
    ({"modle": "thelen2003", "muscle": [_muscle()]}, r"muscle set: unknown field 'modle'"),
    ({"muscle": [_muscle(thelen2003={"Af": 0.3})]}, r"muscle 'm1': gives thelen2003 parameters but the muscle "
                                                     r"set's model is 'thesis' \(add model = \"thelen2003\""),
    ({"model": "thelen2003", "muscle": [_muscle(thelen2003={"AF": 0.3})]}, r"muscle 'm1': thelen2003: unknown "
                                                                            r"field 'AF'"),
    ({"model": "thelen2003", "muscle": [_muscle(thelen2003={"Flen": 0.9})]}, r"set.toml: muscle 'm1': "
                                                                              r"thelen2003.Flen = 0.9 must be > 1"),
    ({"model": "thelen2003", "muscle": [_muscle(thelen2003=0.3)]}, r"thelen2003 must be a table"),
])
def test_bad_muscle_models_and_thelen_parameters_name_the_file_and_the_item(data, match):
    with pytest.raises(InputError, match=match):
        muscle_set_from_dict(data, "set.toml")


def test_a_thelen2003_set_reads_back_from_its_toml_to_the_bit():
    data = {"model": "thelen2003", "muscle": [_muscle(a_min=0.01, thelen2003={"Af": 0.3, "KshapeActive": 0.5})]}
    s = muscle_set_from_dict(data)
    again = muscle_set_from_dict(tomllib.loads(muscle_set_toml(s)))
    assert again.model == "thelen2003" and again.muscles == s.muscles


# --------------------------------------------------------------------------- the declared format

def test_the_format_reference_in_the_authoring_guide_is_current():
    page = (REPO / "docs" / "authoring.md").read_text(encoding="utf-8")
    assert page == with_reference(page), "out of date: python -m pipeline.musculoskeletal docs/authoring.md"
    assert all(f"| `{k.name}` |" in page for table in FORMAT for k in table.keys)


@pytest.mark.parametrize("key", [k for k in MUSCLE_TABLE.required if k != "name"])
def test_every_required_muscle_key_is_refused_when_missing(key):
    entry = _muscle()
    del entry[key]
    with pytest.raises(InputError, match=f"muscle 'm1': missing field '{key}'"):
        muscle_set_from_dict({"muscle": [entry]})


def test_every_declared_key_is_read():
    thesis = _muscle(pennation=0.1, Ldot0=0.5, a_min=0.1, a_max=0.9, fiber_types=[
        {"name": "S", "share": 1.0, "F": 0.01, "R": 0.002, "LD": 10, "LR": 10}])
    thesis["path"][1] |= {"active": {"joint": "j", "range": [0.0, 1.0]}}
    thesis["path"].insert(1, {"link": "b", "moving": {"joint": "j", "q": [0.0, 1.0], "x": [0, 1], "y": [0, 0],
                                                       "z": [0, 0], "dx": [1, 1], "dy": [0, 0], "dz": [0, 0]}})
    s = muscle_set_from_dict({"model": "thesis", "defaults": {"fatigue": {"F": 0.1, "R": 0.1, "LD": 1, "LR": 1}},
                              "muscle": [thesis], "source": {"anything": 1}})
    assert s["m1"].parameters.a_max == 0.9 and s["m1"].path[2].active == ("j", 0.0, 1.0)
    every = {name: getattr(Thelen2003Parameters(), name) * 1.01 for name in THELEN2003_TABLE.names}
    every["fv_linear_extrap_threshold"] = 0.99
    every["maximum_pennation_angle"] = 1.0
    s = muscle_set_from_dict({"model": "thelen2003", "muscle": [_muscle(thelen2003=every)]})
    assert s["m1"].thelen2003 == Thelen2003Parameters(**every)


@pytest.mark.parametrize("key, allowed, refused, accepted", [
    ("F0", "> 0", 0.0, 1e-9),
    ("L0", "> 0", 0.0, 1e-9),
    ("tendon_length", "≥ 0", -1e-9, 0.0),
    ("pennation", "[0, π/2)", math.pi / 2, 0.0),
    ("Ldot0", "> 0", 0.0, 1e-9),
    ("a_min", "[0, 1], ≤ a_max", -1e-9, 0.0),
    ("a_max", "[0, 1]", 1.0 + 1e-9, 1.0),
])
def test_the_declared_bounds_of_a_muscles_numbers_are_the_readers(key, allowed, refused, accepted):
    (declared,) = [k for k in MUSCLE_TABLE.keys if k.name == key]
    assert declared.allowed == allowed and declared.type == "number"
    with pytest.raises(InputError, match=f"muscle 'm1': {key} = "):
        muscle_set_from_dict({"muscle": [_muscle(**{key: refused})]})
    assert getattr(muscle_set_from_dict({"muscle": [_muscle(**{key: accepted})]})["m1"].parameters, key) == accepted


def test_the_declared_defaults_are_the_muscle_models():
    defaults = {k.name: k.default for k in MUSCLE_TABLE.keys}
    p = muscle_set_from_dict({"muscle": [_muscle()]})["m1"].parameters
    assert (defaults["pennation"], defaults["a_min"], defaults["a_max"]) == ("0", "0", "1")
    assert (p.pennation, p.a_min, p.a_max, p.Ldot0) == (0.0, 0.0, 1.0, pytest.approx(10 * p.L0))
    assert [float(k.default) for k in THELEN2003_TABLE.keys] == pytest.approx(
        [getattr(Thelen2003Parameters(), k.name) for k in THELEN2003_TABLE.keys], rel=1e-6)


@pytest.mark.parametrize("over, message", [
    ({"fatigue": {"F": 0.01, "R": 0.002, "LD": 10, "LR": 10, "ld": 3}}, "fiber type 1: unknown field 'ld'"),
    ({"fiber_types": [{"name": "S", "share": 1.0, "F": 0.01, "R": 0.002, "LD": 10, "LR": 10, "Share": 1}]},
     "fiber type 1: unknown field 'Share'"),
    ({"path": [{"link": "a", "xyz": [0, 0, 0], "active": {"joint": "j", "rnage": [0, 1]}},
               {"link": "b", "xyz": [0, 0, 0.3]}]}, "path point 1: active: unknown field 'rnage'"),
])
def test_a_misspelt_key_in_a_fatigue_or_active_table_is_refused_not_ignored(over, message):
    with pytest.raises(InputError, match=message):
        muscle_set_from_dict({"muscle": [_muscle(**over)]})


def test_a_name_in_the_defaults_is_refused():
    with pytest.raises(InputError, match="defaults: unknown field 'name'"):
        muscle_set_from_dict({"defaults": {"name": "m0"}, "muscle": [_muscle()]})
