"""Bad input to the muscle models and OpenSim's semantics: one line naming the file, the item and the fix
(tests/catalogue.py)."""

import pytest

pytestmark = pytest.mark.catalogue


def test_an_unknown_muscle_model_is_refused(workspace):
    limb = workspace.robot("lower_limb")
    workspace.edit(limb / "muscles.toml", "[source]", 'model = "hill"\n\n[source]')
    result = workspace.run("run", limb / "walk.toml", "--out", workspace.root / "out")
    result.refused(2, "muscles.toml", "model", "unknown muscle model 'hill'", '"thelen2003"')
    workspace.unchanged()


def test_thelen2003_parameters_in_a_thesis_set_are_refused(workspace):
    limb = workspace.robot("lower_limb")
    workspace.edit(limb / "muscles.toml", 'name = "bifemlh_r"', 'name = "bifemlh_r"\nthelen2003 = { Af = 0.3 }')
    result = workspace.run("run", limb / "walk.toml", "--out", workspace.root / "out")
    result.refused(2, "muscles.toml", "muscle 'bifemlh_r'", "thelen2003", 'model = "thelen2003"')
    workspace.unchanged()


def test_a_thelen2003_parameter_out_of_range_names_the_muscle_and_the_parameter(workspace):
    body = workspace.robot("whole_body")
    workspace.edit(body / "muscles.toml", "Flen = 1.8", "Flen = 0.8")
    result = workspace.run("run", body / "walk.toml", "--out", workspace.root / "out")
    result.refused(2, "muscles.toml", "muscle 'glut_med1_r'", "thelen2003.Flen = 0.8 must be > 1")
    workspace.unchanged()


def test_a_misspelt_semantics_is_refused_with_the_choices(workspace):
    body = workspace.robot("whole_body")
    workspace.edit(body / "walk.toml", '\nsemantics = "opensim"', '\nsemantics = "opensm"')
    result = workspace.run("run", body / "walk.toml", "--out", workspace.root / "out")
    result.refused(2, "walk.toml", "optimization.semantics", "opensim")
    workspace.unchanged()


def test_an_activation_floor_above_a_muscles_ceiling_is_refused(workspace):
    limb = workspace.robot("lower_limb")
    workspace.edit(limb / "muscles.toml", "Ldot0 = 1.09", "Ldot0 = 1.09\na_max = 0.5")
    workspace.edit(limb / "walk.toml", "physiological = true", "physiological = true\nminimum_activation = 0.6")
    result = workspace.run("run", limb / "walk.toml", "--out", workspace.root / "out")
    result.refused(2, "walk.toml", "optimization.minimum_activation", "a_max")
    workspace.unchanged()


def test_a_forward_study_refuses_a_thelen2003_set(workspace):
    rig = workspace.robot("verification_rig")
    workspace.edit(rig / "muscles.toml", "# Muscles of the verification rig", 'model = "thelen2003"\n# Muscles of the')
    result = workspace.run("run", rig / "cardioid.toml", "--out", workspace.root / "out")
    result.refused(2, "cardioid.toml", "muscles", "thelen2003", 'model = "thesis"')
    workspace.unchanged()


def test_elastic_tendons_refuse_a_thesis_muscle_set(workspace):
    rig = workspace.robot("verification_rig")
    workspace.edit(rig / "cardioid.toml", 'muscles = "muscles.toml"', 'muscles = "muscles.toml"\ntendon = "elastic"')
    result = workspace.run("run", rig / "cardioid.toml", "--out", workspace.root / "out")
    result.refused(2, "cardioid.toml", "tendon", "Thelen2003", 'model = "thelen2003"')
    workspace.unchanged()


@pytest.mark.parametrize("edit, item", [
    (("[integrator]", "[fatigue]\nenabled = true\n\n[integrator]"), "fatigue.enabled"),
    (("initial = 0.05", "initial = 0.05\ntau_rise = 0.01"), "activations.tau_rise"),
])
def test_elastic_tendons_refuse_what_they_do_not_model(workspace, edit, item):
    arm = workspace.robot("arm26")
    workspace.edit(arm / "forward_elastic.toml", *edit)
    result = workspace.run("run", arm / "forward_elastic.toml", "--out", workspace.root / "out")
    result.refused(2, "forward_elastic.toml", item, "elastic tendons")
    workspace.unchanged()


def test_a_millard2012_curve_property_out_of_range_names_the_muscle_the_curve_and_the_property(workspace):
    limb = workspace.robot("lower_limb")
    workspace.edit(limb / "muscles.toml", "[source]", 'model = "millard2012"\n\n[source]')
    workspace.edit(limb / "muscles.toml", 'name = "bifemlh_r"',
                   'name = "bifemlh_r"\nmillard2012 = { ForceVelocityCurve = { isometric_slope = 0.5 } }')
    result = workspace.run("run", limb / "walk.toml", "--out", workspace.root / "out")
    result.refused(2, "muscles.toml", "muscle 'bifemlh_r'", "millard2012.ForceVelocityCurve.isometric_slope = 0.5",
                   "must be > 1")
    workspace.unchanged()


def test_elastic_tendons_refuse_a_millard2012_muscle_set(workspace):
    limb = workspace.robot("lower_limb")
    workspace.edit(limb / "muscles.toml", "[source]", 'model = "millard2012"\n\n[source]')
    workspace.edit(limb / "walk.toml", 'muscles = "muscles.toml"', 'muscles = "muscles.toml"\ntendon = "elastic"')
    result = workspace.run("run", limb / "walk.toml", "--out", workspace.root / "out")
    result.refused(2, "walk.toml", "tendon", "model is 'millard2012'", 'model = "thelen2003"')
    workspace.unchanged()


def test_importing_thelen_muscles_as_millard2012_is_refused_naming_their_own_model(workspace):
    arm = workspace.robot("arm26")
    result = workspace.run("import-osim", arm / "arm26.osim", "--bodies", "base", "r_humerus", "r_ulna_radius_hand",
                           "--muscles", "TRIlong", "--muscle-model", "millard2012", "--out", workspace.root / "arm")
    result.refused(2, "arm26.osim", "forceset/TRIlong", "is a Thelen2003Muscle, not a Millard2012EquilibriumMuscle",
                   "--muscle-model thelen2003 (its own model)")
    workspace.unchanged()
