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


def test_a_wrap_torus_is_refused_naming_it_and_nothing_is_written(workspace):
    arm = workspace.robot("arm26")
    workspace.edit(arm / "arm26.osim", '<WrapEllipsoid name="TRIlonghh">', '<WrapTorus name="TRIlonghh">')
    workspace.edit(arm / "arm26.osim", "</WrapEllipsoid>", "</WrapTorus>")
    result = workspace.run("import-osim", arm / "arm26.osim", "--bodies", "base", "r_humerus", "r_ulna_radius_hand",
                           "--muscles", "TRIlong", "--out", workspace.root / "arm")
    result.refused(2, "arm26.osim", "forceset/TRIlong/TRIlonghh", "WrapTorus is not supported", "--drop-wrap")
    workspace.unchanged()
