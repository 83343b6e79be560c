"""Bad input around wrapping surfaces, run as a user runs it (the catalogue harness, tests/catalogue.py):
one line on stderr naming the file, the item and the fix, and nothing outside the results folder changed."""

from __future__ import annotations

SURFACE = '''[[surface]]
name = "elbow"
kind = "cylinder"
link = "arm"
xyz = [0.0, 0.0, 0.0]
rotation = [0.0, 0.0, 0.0]
radius = 0.02
length = 0.05

[[muscle]]
name = "BIClong"'''


def test_a_wrap_over_an_undeclared_surface_is_refused(workspace):
    limb = workspace.robot("upper_limb")
    workspace.edit(limb / "muscles.toml", 'name = "BIClong"', 'name = "BIClong"\nwraps = [{ surface = "elbow" }]')
    result = workspace.run("run", limb / "hold_150N.toml", "--out", workspace.root / "out")
    result.refused(2, "muscles.toml", "muscle 'BIClong': wrap 1", "surface 'elbow' is not declared", "[[surface]]")
    workspace.unchanged()


def test_a_misspelt_surface_field_is_refused(workspace):
    limb = workspace.robot("upper_limb")
    workspace.edit(limb / "muscles.toml", '[[muscle]]\nname = "BIClong"', SURFACE.replace("radius", "radus"))
    result = workspace.run("run", limb / "hold_150N.toml", "--out", workspace.root / "out")
    result.refused(2, "muscles.toml", "surface 'elbow'", "unknown field 'radus'", "radius")
    workspace.unchanged()


def test_a_surface_on_an_unknown_link_is_refused(workspace):
    limb = workspace.robot("upper_limb")
    workspace.edit(limb / "muscles.toml", '[[muscle]]\nname = "BIClong"', SURFACE.replace('"arm"', '"humerus"') +
                   '\nwraps = [{ surface = "elbow", range = [1, 2] }]')
    result = workspace.run("run", limb / "hold_150N.toml", "--out", workspace.root / "out")
    result.refused(2, "muscles.toml", "surface 'elbow'", "link 'humerus' is not in upper_limb.urdf", "forearm")
    workspace.unchanged()


def test_a_wrap_object_of_an_unsupported_kind_is_refused_naming_it_and_nothing_is_written(workspace):
    arm = workspace.robot("arm26")
    workspace.edit(arm / "arm26.osim", '<WrapEllipsoid name="TRIlonghh">', '<WrapDoubleCylinderObst name="TRIlonghh">')
    workspace.edit(arm / "arm26.osim", "</WrapEllipsoid>", "</WrapDoubleCylinderObst>")
    result = workspace.run("import-osim", arm / "arm26.osim", "--bodies", "base", "r_humerus", "r_ulna_radius_hand",
                           "--muscles", "TRIlong", "--out", workspace.root / "arm")
    result.refused(2, "arm26.osim", "forceset/TRIlong/TRIlonghh", "WrapDoubleCylinderObst is not supported",
                   "--drop-wrap")
    workspace.unchanged()


def test_a_wrap_torus_whose_inner_radius_reaches_its_outer_one_is_refused_at_import(workspace):
    arm = workspace.robot("arm26")
    workspace.edit(arm / "arm26.osim", '<WrapEllipsoid name="TRIlonghh">', '<WrapTorus name="TRIlonghh">')
    workspace.edit(arm / "arm26.osim", "</WrapEllipsoid>", "<inner_radius>0.05</inner_radius>"
                   "<outer_radius>0.02</outer_radius></WrapTorus>")
    result = workspace.run("import-osim", arm / "arm26.osim", "--bodies", "base", "r_humerus", "r_ulna_radius_hand",
                           "--muscles", "TRIlong", "--out", workspace.root / "arm")
    result.refused(2, "arm26.osim", "bodyset/r_humerus/TRIlonghh", "inner_radius 0.05 and outer_radius 0.02",
                   "the tube's radius")
    workspace.unchanged()


TORUS = SURFACE.replace('kind = "cylinder"', 'kind = "torus"').replace("radius = 0.02\nlength = 0.05",
                                                                       "inner_radius = 0.01\nouter_radius = 0.03")


def refused_torus(workspace, old, new, *fragments):
    """The upper limb's hold with the elbow torus edited (``old`` → ``new``): refused, nothing written."""
    limb = workspace.robot("upper_limb")
    workspace.edit(limb / "muscles.toml", '[[muscle]]\nname = "BIClong"', TORUS.replace(old, new))
    result = workspace.run("run", limb / "hold_150N.toml", "--out", workspace.root / "out")
    result.refused(2, "muscles.toml", "surface 'elbow'", *fragments)
    workspace.unchanged()


def test_a_torus_whose_inner_radius_is_not_below_its_outer_one_is_refused(workspace):
    refused_torus(workspace, "outer_radius = 0.03", "outer_radius = 0.01",
                  "0 < inner_radius < outer_radius", "the tube's radius")


def test_a_torus_of_non_positive_inner_radius_is_refused(workspace):
    refused_torus(workspace, "inner_radius = 0.01", "inner_radius = -0.01", "0 < inner_radius < outer_radius")


def test_a_torus_without_its_outer_radius_is_refused(workspace):
    refused_torus(workspace, "outer_radius = 0.03\n", "", "missing outer_radius")


def test_a_torus_given_a_radius_is_refused(workspace):
    refused_torus(workspace, "inner_radius = 0.01", "radius = 0.01\ninner_radius = 0.01",
                  "a torus has inner_radius and outer_radius [m], no radius")


def test_a_cylinder_given_an_inner_radius_is_refused(workspace):
    limb = workspace.robot("upper_limb")
    cylinder = SURFACE.replace("length = 0.05", "length = 0.05\ninner_radius = 0.01")
    workspace.edit(limb / "muscles.toml", '[[muscle]]\nname = "BIClong"', cylinder)
    result = workspace.run("run", limb / "hold_150N.toml", "--out", workspace.root / "out")
    result.refused(2, "muscles.toml", "surface 'elbow'", "only a torus has inner_radius and outer_radius",
                   'kind = "torus"')
    workspace.unchanged()
