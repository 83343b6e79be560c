"""OpenSim → URDF + muscle set: the generated limbs against OpenSim 4.6 (through Pinocchio)."""

from __future__ import annotations

import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import trimesh

from muscles.thelen2003 import PARAMETER_NAMES as THELEN_NAMES
from pipeline.cli import main
from pipeline.errors import InputError
from pipeline.io.osim.command import import_files
from pipeline.io.osim.geometry import read_vtp
from pipeline.io.osim.limb import SAMPLE_TOLERANCE, fixed_center_fit, import_limb, sample_function
from pipeline.io.osim.reader import read_osim
from pipeline.multibody.natural_coordinates import load_model
from pipeline.multibody.pinocchio_bridge import PinocchioBridge
from pipeline.multibody.rotations import rotation_about
from pipeline.musculoskeletal.muscle_set import load_muscle_set

REPO = Path(__file__).resolve().parents[1]
GAIT_DIR = REPO / "robots" / "gait2392"
GAIT = GAIT_DIR / "subject01_simbody.osim"
TRIAL = GAIT_DIR / "subject01_walk1_ik.mot"
ARM = REPO / "robots" / "arm26" / "arm26.osim"
EXPECTED = REPO / "tests" / "data" / "opensim"
LEG_BODIES = ["pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r"]
LEG_MUSCLES = ["bifemlh_r", "bifemsh_r", "semimem_r", "semiten_r", "rect_fem_r", "vas_med_r",
               "vas_int_r", "vas_lat_r", "med_gas_r", "lat_gas_r", "soleus_r", "tib_ant_r"]
LEG_COORDS = ["hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r"]
ARM_MUSCLES = ["TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA"]


def expected(name):
    return np.genfromtxt(EXPECTED / name, delimiter=",", names=True)


class UrdfPaths:
    """Path lengths on a generated URDF (Pinocchio forward kinematics) and muscle set."""

    def __init__(self, urdf: Path, muscles: Path):
        self.model = pin.buildModelFromUrdf(str(urdf))
        self.data = self.model.createData()
        self.set = load_muscle_set(muscles)
        self.frames = {p.link: self.model.getFrameId(p.link) for m in self.set.muscles for p in m.path}

    def lengths(self, values: dict[str, float]) -> np.ndarray:
        q = pin.neutral(self.model)
        for name, v in values.items():
            q[self.model.joints[self.model.getJointId(name)].idx_q] = v
        pin.framesForwardKinematics(self.model, self.data, q)
        out = []
        for m in self.set.muscles:
            pts = []
            for p in m.path:
                if p.active and not p.active[1] <= values[p.active[0]] <= p.active[2]:
                    continue
                X = self.data.oMf[self.frames[p.link]]
                pts.append(X.rotation @ p.position(values) + X.translation)
            out.append(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
        return np.array(out)

    def moment_arms(self, values, coordinate, step=1e-6):
        hi, lo = dict(values), dict(values)
        hi[coordinate] += step
        lo[coordinate] -= step
        return -(self.lengths(hi) - self.lengths(lo)) / (2 * step)


def leg_command(out: Path, *extra) -> list[str]:
    return ["-q", "import-osim", str(GAIT), "--bodies", *LEG_BODIES, "--muscles", *LEG_MUSCLES,
            "--motion", str(TRIAL), "--weld", "subtalar_angle_r", "mtp_angle_r", "--muscle-model", "thesis",
            "--out", str(out), *extra]


@pytest.fixture(scope="module")
def leg(tmp_path_factory):
    out = tmp_path_factory.mktemp("lower_limb") / "lower_limb"
    limb = import_files(GAIT, LEG_BODIES, LEG_MUSCLES, out, weld=["subtalar_angle_r", "mtp_angle_r"],
                        motion_path=TRIAL, muscle_model="thesis")
    return limb, out


@pytest.fixture(scope="module")
def arm26(tmp_path_factory):
    out = tmp_path_factory.mktemp("arm26") / "arm26"
    limb = import_files(ARM, ["base", "r_humerus", "r_ulna_radius_hand"], ARM_MUSCLES, out, drop_wrap=True)
    return limb, out


# --------------------------------------------------------------------------- pieces

def test_fixed_center_fit_recovers_a_true_revolute():
    axis = np.array([0.0, 0.0, 1.0])
    c0, d0 = np.array([0.01, -0.4, 0.002]), np.array([0.005, 0.02, 0.0])
    q = np.linspace(-1.2, 0.1, 40)
    R = np.array([rotation_about(axis, a) for a in q])
    t = c0 + np.einsum("kij,j->ki", R, d0)
    fit = fixed_center_fit(R, t, axis)
    assert np.allclose(fit.center, c0, atol=1e-12) and np.allclose(fit.offset, d0, atol=1e-12)
    assert np.max(np.abs(fit.errors)) < 1e-12


def test_moving_point_samples_stay_within_tolerance_of_the_spline():
    model = read_osim(GAIT)
    p = model.muscles["vas_int_r"].points[-1]
    lo, hi = model.coordinates["knee_angle_r"].range
    dense = np.linspace(lo, hi, 20001)
    for f in p.location_functions[:2]:
        q = sample_function(f, lo, hi)
        assert np.max(np.abs(np.interp(dense, q, f(q)) - f(dense))) <= 1.01 * SAMPLE_TOLERANCE


# --------------------------------------------------------------------------- arm26

def test_arm26_urdf_and_muscles_reproduce_opensim_without_wrapping(arm26):
    _, out = arm26
    paths = UrdfPaths(out / "arm26.urdf", out / "muscles.toml")
    assert paths.set.names == ARM_MUSCLES
    for row in expected("arm26_paths_nowrap.csv"):
        values = {"r_shoulder_elev": row["r_shoulder_elev_rad"], "r_elbow_flex": row["r_elbow_flex_rad"]}
        assert np.max(np.abs(paths.lengths(values) - [row[f"{m}_length"] for m in ARM_MUSCLES])) < 1e-6
        arms = paths.moment_arms(values, "r_elbow_flex")
        assert np.max(np.abs(arms - [row[f"{m}_moment_arm_r_elbow_flex"] for m in ARM_MUSCLES])) < 1e-6


def test_arm26_muscle_parameters_are_carried_over(arm26):
    _, out = arm26
    bra = load_muscle_set(out / "muscles.toml")["BRA"].parameters
    assert (bra.F0, bra.L0, bra.tendon_length, bra.pennation) == (987.26, 0.0858, 0.0535, 0.0)
    assert bra.Ldot0 == pytest.approx(10 * 0.0858, rel=1e-15)


def test_wrap_objects_that_cannot_be_imported_are_refused_without_drop_wrap(tmp_path):
    tree = ET.parse(ARM)
    next(el for el in tree.getroot().iter("WrapEllipsoid") if el.get("name") == "TRIlonghh").tag = \
        "WrapDoubleCylinderObst"
    tree.write(tmp_path / "arm26.osim")
    with pytest.raises(InputError, match=r"forceset/TRIlong/TRIlonghh: WrapDoubleCylinderObst is not supported.*"
                                         r"--drop-wrap"):
        import_limb(read_osim(tmp_path / "arm26.osim"), ["base", "r_humerus", "r_ulna_radius_hand"], ["TRIlong"])


# --------------------------------------------------------------------------- lower limb

def test_lower_limb_joints_are_named_after_coordinates(leg):
    _, out = leg
    model = pin.buildModelFromUrdf(str(out / "lower_limb.urdf"))
    assert list(model.names)[1:] == ["ground_pelvis"] + LEG_COORDS
    assert model.joints[1].shortname() == "JointModelFreeFlyer"
    assert model.nv == 6 + 5


def test_lower_limb_keeps_the_model_mass(leg):
    _, out = leg
    model = pin.buildModelFromUrdf(str(out / "lower_limb.urdf"))
    gait = read_osim(GAIT)
    assert sum(i.mass for i in model.inertias) == pytest.approx(sum(gait.bodies[b].mass for b in LEG_BODIES), rel=1e-12)
    assert model.existFrame("calcn_r") and model.existFrame("toes_r")


def test_subtalar_and_mtp_are_welded_at_the_trial_mean(leg):
    limb, _ = leg
    trial = np.loadtxt(TRIAL, skiprows=11)
    assert limb.welded["subtalar_angle_r"] == pytest.approx(np.radians(trial[:, 12].mean()), abs=1e-12)
    assert limb.welded["mtp_angle_r"] == 0.0


def test_lower_limb_paths_are_within_the_knee_fit_error(leg):
    """Read by Pinocchio, which ignores the exact knee's extension, the URDF is the fixed-centre knee:
    every tibia point is off by e(q) (same for all), one segment per muscle crosses the
    knee, so |ΔL| <= max|e| + sampling tolerance; muscles not crossing the knee are exact."""
    limb, out = leg
    (fit,) = limb.fits
    assert fit.coordinate == "knee_angle_r"
    paths = UrdfPaths(out / "lower_limb.urdf", out / "muscles.toml")
    ref = expected("gait2392_right_leg_paths.csv")[::3]
    bound = fit.error_max + 2 * SAMPLE_TOLERANCE
    for row in ref:
        values = {c: row[f"{c}_rad"] for c in LEG_COORDS}
        err = paths.lengths(values) - [row[f"{m}_length"] for m in LEG_MUSCLES]
        assert np.all(np.abs(err[:10]) <= bound)
        # soleus, tibialis anterior: exact but for the welded subtalar (trial spread 3e-7 rad)
        assert np.all(np.abs(err[10:]) < 1e-7)
        knee = paths.moment_arms(values, "knee_angle_r") - [row[f"{m}_moment_arm_knee_angle_r"] for m in LEG_MUSCLES]
        assert np.all(np.abs(knee) <= fit.rate_error_max + 2 * fit.error_max + 3e-4)
        ankle = paths.moment_arms(values, "ankle_angle_r") - [row[f"{m}_moment_arm_ankle_angle_r"] for m in LEG_MUSCLES]
        assert np.all(np.abs(ankle) <= 2 * fit.error_max)
        assert np.all(np.abs(ankle[10:]) < 1e-6)


def test_knee_fit_error_is_under_a_millimetre_over_the_trial(leg):
    limb, _ = leg
    (fit,) = limb.fits
    lo, hi = fit.fit_range
    trial = np.radians(np.loadtxt(TRIAL, skiprows=11)[:, 10])
    assert (lo, hi) == (pytest.approx(trial.min()), pytest.approx(trial.max()))
    assert fit.error_max < 1e-3 < fit.error_max_full


def test_conditional_and_moving_points_are_written(leg):
    _, out = leg
    vas_lat = load_muscle_set(out / "muscles.toml")["vas_lat_r"].path
    assert [p.active[0] if p.active else None for p in vas_lat] == [None, None, "knee_angle_r", "knee_angle_r", None]
    assert vas_lat[2].active[1:] == pytest.approx((-2.61799388, -1.21003677))
    joint, q, _ = vas_lat[4].moving
    # the table covers the coordinate's range [-2.0944, 0.17453] and its splines' straight tails beyond
    assert joint == "knee_angle_r" and q[0] <= -2.0943951 and q[-1] >= 0.17453293
    assert {-2.0943951, 0.17453293} <= set(q)


def test_moving_points_are_opensims_splines_with_their_slopes(leg):
    """Cubic Hermite interpolation at the splines' knots is the splines: positions and slopes agree
    with OpenSim's MovingPathPoint over the whole knee range and beyond it."""
    _, out = leg
    model = read_osim(GAIT)
    written = load_muscle_set(out / "muscles.toml")
    q = np.linspace(-2.5, 0.6, 3101)
    for name in ("rect_fem_r", "vas_med_r", "vas_int_r", "vas_lat_r"):
        (opensim,) = [p for p in model.muscles[name].points if p.kind == "moving"]
        (ours,) = [p for p in written[name].path if p.moving]
        assert ours.moving_slopes is not None and len(ours.moving[1]) < 40
        expected = np.array([opensim.local_position(model.values({"knee_angle_r": v})) for v in q])
        assert np.abs(ours.table()(q) - expected).max() < 1e-15
        h = 1e-7
        slope = np.array([opensim.local_position(model.values({"knee_angle_r": v + h}))
                          - opensim.local_position(model.values({"knee_angle_r": v - h})) for v in q]) / (2 * h)
        assert np.abs(ours.table().derivative()(q) - slope).max() < 1e-9


def test_the_knee_is_written_exact_and_plain_urdf_readers_see_the_fixed_centre(leg, tmp_path):
    """The exact knee's URDF without its extension is the --coupled fixed-centre URDF: Pinocchio reads both
    as the same limb, and natmus reads the fixed-centre one as Pinocchio does."""
    limb, out = leg
    (knee,) = [j for j in limb.joints if j.coupling is not None]
    assert knee.name == "knee_angle_r" and "natmus:coupled_translation" in (out / "lower_limb.urdf").read_text()
    fixed = tmp_path / "fixed" / "lower_limb"
    import_files(GAIT, LEG_BODIES, LEG_MUSCLES, fixed, weld=["subtalar_angle_r", "mtp_angle_r"], motion_path=TRIAL,
                 coupled_joints="fixed-centre")
    assert "natmus" not in (fixed / "lower_limb.urdf").read_text()
    exact_pin, fixed_pin = (pin.buildModelFromUrdf(str(d / "lower_limb.urdf")) for d in (out, fixed))
    rng = np.random.default_rng(5)
    for _ in range(5):
        qp = pin.randomConfiguration(fixed_pin, -np.ones(fixed_pin.nq), np.ones(fixed_pin.nq))
        placements = []
        for model in (exact_pin, fixed_pin):
            data = model.createData()
            pin.framesForwardKinematics(model, data, qp)
            placements.append(np.array([data.oMf[model.getFrameId("toes_r")].homogeneous]))
        assert np.abs(placements[0] - placements[1]).max() < 1e-15
    bridge = PinocchioBridge(load_model(fixed / "lower_limb.urdf"))
    qp, vp, _ = bridge.random_state(rng)
    _, qd, _ = bridge.to_natural(qp, vp)
    assert bridge.model.kinetic_energy(qd) == pytest.approx(
        pin.computeKineticEnergy(bridge.pin_model, bridge.pin_data, qp, vp), rel=1e-10)


def test_written_muscle_sets_read_back_as_the_imported_ones(leg, arm26):
    for limb, out in (leg, arm26):
        assert load_muscle_set(out / "muscles.toml").muscles == limb.muscle_set.muscles


def test_muscle_set_source_names_the_model_and_each_point(leg):
    limb, out = leg
    source = tomllib.loads((out / "muscles.toml").read_text())["source"]
    assert source["model_file"] == "subject01_simbody.osim" and "CCBY 3.0" in source["credits"]
    vas_lat = source["muscles"]["vas_lat_r"]
    assert vas_lat["opensim_class"] == "Thelen2003Muscle"
    assert len(vas_lat["path_points"]) == len(limb.muscle_set["vas_lat_r"].path)
    assert vas_lat["path_points"][2] == "vas_lat_r-P3 (conditional)"


def assert_committed_files_are(out: Path) -> None:
    """The URDF, the muscle set and the meshes in ``robots/<out's name>`` are those the import wrote in ``out``."""
    def generated(folder: Path) -> list[str]:
        meshes = [f"meshes/{p.name}" for p in (folder / "meshes").iterdir()]
        return sorted([f"{folder.name}.urdf", "muscles.toml"] + meshes)
    committed = REPO / "robots" / out.name
    assert generated(committed) == generated(out)
    for name in generated(out):
        assert (committed / name).read_text() == (out / name).read_text(), name


def test_committed_lower_limb_files_are_what_the_command_writes(leg):
    assert_committed_files_are(leg[1])


def test_committed_arm26_files_are_what_the_command_writes(arm26):
    assert_committed_files_are(arm26[1])


# --------------------------------------------------------------------------- bones

def test_each_link_shows_the_bones_opensim_draws_on_its_body_with_their_scale_factors(leg):
    _, out = leg
    urdf = ET.parse(out / "lower_limb.urdf").getroot()
    meshes = {link.get("name"): [(m.get("filename"), m.get("scale")) for m in link.iterfind("visual/geometry/mesh")]
              for link in urdf.iterfind("link")}
    assert meshes["tibia_r"] == [("meshes/tibia_r.obj", "0.988523 0.988523 0.988523"),
                                 ("meshes/fibula.obj", "0.988523 0.988523 0.988523")]
    assert [m for m, _ in meshes["pelvis"]] == ["meshes/sacrum.obj", "meshes/pelvis.obj", "meshes/l_pelvis.obj"]
    assert meshes["ground"] == [("meshes/treadmill.obj", "1.0 1.0 1.0")]       # the base is OpenSim's ground
    assert meshes["knee_angle_r_link"] == [] and meshes["femur_r"][0][1] == "1.14724 1.14724 1.14724"


def test_converted_meshes_hold_the_vtp_points_and_its_polygons_as_triangles(leg):
    _, out = leg
    vertices, triangles = read_vtp(GAIT_DIR / "Geometry" / "foot.vtp")     # triangles and quadrilaterals
    mesh = trimesh.load(out / "meshes" / "foot.obj", force="mesh", process=False)
    assert np.array_equal(mesh.vertices, vertices) and np.array_equal(mesh.faces, triangles)
    polygons = ET.parse(GAIT_DIR / "Geometry" / "foot.vtp").getroot().find("PolyData/Piece/Polys")
    offsets = np.array(polygons.find("DataArray[@Name='offsets']").text.split(), int)
    assert len(triangles) == np.sum(np.diff(offsets, prepend=0) - 2)         # a fan of n - 2 per n-gon


def test_pinocchio_loads_the_bones_from_the_urdf(arm26):
    _, out = arm26
    urdf = str(out / "arm26.urdf")
    model = pin.buildModelFromUrdf(urdf)
    visuals = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.VISUAL, package_dirs=[str(out)])
    assert visuals.ngeoms == len(list((out / "meshes").iterdir())) == 36
    humerus = next(g for g in visuals.geometryObjects if g.meshPath.endswith("arm_r_humerus.obj"))
    assert model.frames[humerus.parentFrame].name == "r_humerus"
    assert humerus.geometry.num_vertices == len(read_vtp(ARM.parent / "Geometry" / "arm_r_humerus.vtp")[0])


def test_meshes_found_nowhere_are_noted_and_the_limb_is_written_without_them(tmp_path, capsys):
    model = tmp_path / "arm26.osim"
    model.write_bytes(ARM.read_bytes())                     # no Geometry/ beside this copy
    out = tmp_path / "fore"
    command = ["import-osim", str(model), "--bodies", "r_ulna_radius_hand", "--muscles", "BRA", "--drop-wrap",
               "--out", str(out)]
    assert main(command) == 0
    assert "meshes not found beside the model, in its Geometry/ or in --geometry, so not drawn: r_humerus " \
           "(arm_r_humerus.vtp); r_ulna_radius_hand (arm_r_ulna.vtp, arm_r_radius.vtp," in capsys.readouterr().out
    assert not (out / "meshes").exists() and "<visual>" not in (out / "fore.urdf").read_text()
    assert main(command + ["--geometry", str(ARM.parent / "Geometry"), "--overwrite"]) == 0
    assert len(list((out / "meshes").iterdir())) == 1 + 29 and "<visual>" in (out / "fore.urdf").read_text()
    assert main(command + ["--overwrite"]) == 0                   # meshes/ is the import's: replaced whole
    assert not (out / "meshes").exists()


@pytest.mark.parametrize("text, message", [
    ('<VTKFile type="PolyData"><PolyData><Piece NumberOfPoints="3" NumberOfPolys="1"><Points>'
     '<DataArray format="binary">AAAA</DataArray></Points></Piece></PolyData></VTKFile>',
     r"Piece 1 Points: DataArray in 'binary' format: only ASCII is read"),
    ('<VTKFile type="PolyData"><PolyData><Piece NumberOfPoints="3" NumberOfStrips="1"/></PolyData></VTKFile>',
     r"Piece 1: triangle strips are not read"),
    ('<VTKFile type="PolyData"><PolyData><Piece NumberOfPoints="3" NumberOfPolys="1"><Points><DataArray>'
     '0 0 0 1 0 0 0 1 0</DataArray></Points><Polys><DataArray Name="connectivity">0 1 3</DataArray>'
     '<DataArray Name="offsets">3</DataArray></Polys></Piece></PolyData></VTKFile>',
     r"Piece 1: polygon offsets or connectivity do not fit the points"),
    ('<VTKFile type="UnstructuredGrid"/>', r"not VTK XML PolyData"),
], ids=["binary", "strips", "index beyond the points", "not polydata"])
def test_a_vtp_file_the_reader_cannot_convert_is_refused_naming_it(tmp_path, text, message):
    path = tmp_path / "bone.vtp"
    path.write_text(text)
    with pytest.raises(InputError, match=r"bone.vtp: " + message):
        read_vtp(path)


WHOLE_BODIES = ["pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r", "femur_l", "tibia_l", "talus_l",
                "calcn_l", "toes_l", "torso"]


def test_committed_whole_body_files_are_what_the_command_writes(tmp_path):
    out = tmp_path / "whole_body"
    import_files(GAIT, WHOLE_BODIES, list(read_osim(GAIT).muscles), out, motion_path=TRIAL)
    for name in ("whole_body.urdf", "muscles.toml"):
        assert (REPO / "robots" / "whole_body" / name).read_text() == (out / name).read_text(), name
    command = (REPO / "robots" / "whole_body" / "README.md").read_text().splitlines()[4]
    assert "--muscles " + " ".join(read_osim(GAIT).muscles) + " --motion " in command     # every muscle
    assert "--weld" not in command and command.endswith("--out robots/whole_body")


def thelen_properties(path: Path, muscle: str) -> dict[str, float]:
    """The Thelen2003Muscle properties a model file gives for ``muscle``."""
    el = next(m for m in ET.parse(path).getroot().iter("Thelen2003Muscle") if m.get("name") == muscle)
    return {c.tag: float(c.text) for c in el if c.tag in THELEN_NAMES}


def test_a_thelen2003_import_carries_every_property_and_the_static_optimisation_floor(arm26):
    _, out = arm26
    imported = load_muscle_set(out / "muscles.toml")
    assert imported.model == "thelen2003"
    for m in imported.muscles:
        given = thelen_properties(ARM, m.name)
        assert given and {k: getattr(m.thelen2003, k) for k in given} == given
        assert m.thelen2003.minimum_activation == 0.01 == m.parameters.a_min      # OpenSim's default
        assert m.parameters.a_max == 1.0


def test_the_thesis_model_imports_the_five_parameters_only(leg):
    limb, _ = leg
    assert limb.muscle_set.model == "thesis"
    assert all(m.thelen2003 is None and m.parameters.a_min == 0.0 for m in limb.muscle_set.muscles)


def test_a_model_omitting_properties_imports_with_opensims_defaults(tmp_path):
    tree = ET.parse(GAIT)
    for m in tree.getroot().iter("Thelen2003Muscle"):
        for tag in ("max_contraction_velocity", "Flen"):
            m.remove(m.find(tag))
    edited = tmp_path / "omitting.osim"
    tree.write(edited)
    limb = import_limb(read_osim(edited), LEG_BODIES, ["soleus_r"], weld=["subtalar_angle_r", "mtp_angle_r"])
    soleus = limb.muscle_set["soleus_r"]
    assert soleus.parameters.Ldot0 == pytest.approx(10.0 * soleus.parameters.L0, rel=1e-15)
    assert soleus.thelen2003.Flen == 1.4
    assert "max_contraction_velocity" in " ".join(limb.muscle_sources["soleus_r"].changes)


def test_only_the_imported_muscles_are_checked(tmp_path):
    tree = ET.parse(GAIT)
    for m in tree.getroot().iter("Thelen2003Muscle"):
        if m.get("name") != "soleus_r":
            m.find("max_isometric_force").text = "a lot"
    edited = tmp_path / "other_muscles_broken.osim"
    tree.write(edited)
    model = read_osim(edited)
    assert import_limb(model, LEG_BODIES, ["soleus_r"], weld=["subtalar_angle_r", "mtp_angle_r"]).muscle_set.names \
        == ["soleus_r"]
    with pytest.raises(InputError, match=r"forceset/tib_ant_r: <max_isometric_force> is not a list of numbers"):
        import_limb(model, LEG_BODIES, ["tib_ant_r"], weld=["subtalar_angle_r", "mtp_angle_r"])


@pytest.mark.parametrize("path", sorted(REPO.glob("robots/**/*.osim")), ids=lambda p: p.name)
def test_every_opensim_model_in_the_repository_imports_with_all_its_muscles(path):
    model = read_osim(path)
    bodies = [j.child for j in model.joints.values()]           # the JointSet lists parents first
    limb = import_limb(model, bodies, list(model.muscles), drop_wrap=True)
    assert len(limb.muscle_set) == len(model.muscles) > 0 and model.unreadable_muscles == {}


# --------------------------------------------------------------------------- command and errors

def test_command_writes_files_and_refuses_to_overwrite(tmp_path, capsys):
    out = tmp_path / "leg"
    (out).mkdir()
    (out / "study.toml").write_text("kept")
    assert main(leg_command(out)) == 0
    assert {p.name for p in out.iterdir()} == {"leg.urdf", "muscles.toml", "README.md", "meshes", "study.toml"}
    assert main(leg_command(out)) == 2
    assert "already exist" in capsys.readouterr().err
    assert main(leg_command(out, "--overwrite")) == 0
    assert (out / "study.toml").read_text() == "kept"
    assert "CC BY 3.0" in (out / "README.md").read_text()


def test_trial_whose_header_miscounts_its_rows_is_read_with_one_warning_line(tmp_path, capsys):
    trial = tmp_path / "trial.mot"
    trial.write_text("name elbow\ndatarows 300\nrange 0 10\ninDegrees=yes\nendheader\n"
                     "time r_shoulder_elev r_elbow_flex\n"
                     + "".join(f"{0.1 * k:g} 0 {10 * k}\n" for k in range(11)))
    assert main(["import-osim", str(ARM), "--bodies", "base", "r_humerus", "r_ulna_radius_hand",
                 "--muscles", "BRA", "--drop-wrap", "--motion", str(trial), "--weld", "r_shoulder_elev",
                 "--out", str(tmp_path / "arm"), "-q"]) == 0
    assert capsys.readouterr().err.splitlines() == [
        f"warning: {trial}: header: says datarows 300 and range 0 10, but the file has 11 rows, t = 0 … 1 s "
        "(reading the 11 rows there are)"]


def test_muscle_on_a_body_left_out_names_the_point():
    with pytest.raises(InputError, match=r"forceset/ercspn_r/ercspn_r-P\d: point is on body 'torso'"):
        import_limb(read_osim(GAIT), LEG_BODIES, ["ercspn_r"])


def test_unconnected_body_list_is_refused():
    with pytest.raises(InputError, match="parent 'femur_r' of body 'tibia_r' is not imported"):
        import_limb(read_osim(GAIT), ["pelvis", "tibia_r"], ["soleus_r"])


def test_scaled_rotation_cannot_become_a_urdf_joint(tmp_path):
    tree = ET.parse(GAIT)
    knee = [j for j in tree.getroot().find("Model/JointSet/objects") if j.get("name") == "knee_r"][0]
    knee.find("SpatialTransform/TransformAxis/LinearFunction/coefficients").text = "0.5 0"
    path = tmp_path / "scaled.osim"
    tree.write(path)
    with pytest.raises(InputError, match=r"jointset/knee_r/rotation1: rotation is LinearFunction of 'knee_angle_r'"):
        import_limb(read_osim(path), LEG_BODIES, ["soleus_r"])


def test_trial_without_in_degrees_is_refused_and_nothing_is_written(tmp_path):
    lines = TRIAL.read_text().splitlines()
    trial = tmp_path / "trial.mot"
    trial.write_text("\n".join(l for l in lines if not l.startswith("inDegrees")) + "\n")
    out = tmp_path / "leg"
    with pytest.raises(InputError, match=r"trial.mot: header inDegrees: the header does not say"):
        import_files(GAIT, LEG_BODIES, ["soleus_r"], out, weld=["subtalar_angle_r", "mtp_angle_r"],
                     motion_path=trial)
    assert not out.exists()


def test_free_coordinate_without_a_range_is_refused(tmp_path):
    tree = ET.parse(ARM)
    coord = tree.getroot().find(".//Coordinate[@name='r_elbow_flex']")
    coord.remove(coord.find("range"))
    path = tmp_path / "norange.osim"
    tree.write(path)
    with pytest.raises(InputError, match=r"jointset/r_elbow/r_elbow_flex: range \[-inf, inf\]"):
        import_limb(read_osim(path), ["base", "r_humerus", "r_ulna_radius_hand"], ["BRA"], drop_wrap=True)


def test_written_files_follow_the_umask_like_any_other_file(tmp_path):
    import os

    old = os.umask(0o022)
    try:
        import_files(ARM, ["r_ulna_radius_hand"], ["BRA"], tmp_path / "fore", drop_wrap=True)
    finally:
        os.umask(old)
    modes = {p.name: p.stat().st_mode & 0o777 for p in (tmp_path / "fore").iterdir()}
    assert modes == {"fore.urdf": 0o644, "muscles.toml": 0o644, "README.md": 0o644, "meshes": 0o755}
    assert {p.stat().st_mode & 0o777 for p in (tmp_path / "fore" / "meshes").iterdir()} == {0o644}


# --------------------------------------------------------------------------- accuracy report

def accuracy_report() -> str:
    """Per-muscle errors of the committed limbs vs OpenSim (``python -m tests.test_osim_import``)."""
    lines = []
    leg = UrdfPaths(REPO / "robots/lower_limb/lower_limb.urdf", REPO / "robots/lower_limb/muscles.toml")
    ref = expected("gait2392_right_leg_paths.csv")
    err = {k: [] for k in ("length", *("hip_flexion_r", "knee_angle_r", "ankle_angle_r"))}
    for row in ref:
        values = {c: row[f"{c}_rad"] for c in LEG_COORDS}
        err["length"].append(leg.lengths(values) - [row[f"{m}_length"] for m in LEG_MUSCLES])
        for c in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r"):
            err[c].append(leg.moment_arms(values, c) - [row[f"{m}_moment_arm_{c}"] for m in LEG_MUSCLES])
    err = {k: np.abs(np.array(v)) * 1e3 for k, v in err.items()}
    lines.append("lower_limb (URDF + muscles.toml, Pinocchio) vs gait2392_right_leg_paths.csv, 211 frames [mm]")
    lines.append("| muscle | length max | length rms | MA hip max | MA knee max | MA knee rms | MA ankle max |")
    lines.append("|---|---|---|---|---|---|---|")
    for k, m in enumerate(LEG_MUSCLES):
        lines.append(f"| {m} | {err['length'][:, k].max():.3f} | {np.sqrt(np.mean(err['length'][:, k] ** 2)):.3f} "
                     f"| {err['hip_flexion_r'][:, k].max():.3f} | {err['knee_angle_r'][:, k].max():.3f} "
                     f"| {np.sqrt(np.mean(err['knee_angle_r'][:, k] ** 2)):.3f} "
                     f"| {err['ankle_angle_r'][:, k].max():.3f} |")
    arm = UrdfPaths(REPO / "robots/arm26/arm26.urdf", REPO / "robots/arm26/muscles.toml")
    for name in ("arm26_paths_nowrap.csv", "arm26_paths.csv"):
        ref = expected(name)
        L, MA = [], []
        for row in ref:
            values = {"r_shoulder_elev": row["r_shoulder_elev_rad"], "r_elbow_flex": row["r_elbow_flex_rad"]}
            L.append(arm.lengths(values) - [row[f"{m}_length"] for m in ARM_MUSCLES])
            MA.append(arm.moment_arms(values, "r_elbow_flex")
                      - [row[f"{m}_moment_arm_r_elbow_flex"] for m in ARM_MUSCLES])
        L, MA = np.abs(np.array(L)), np.abs(np.array(MA))
        lines.append(f"\narm26 (URDF + muscles.toml) vs {name}, 131 elbow angles: max |error| [m]")
        lines.append("| muscle | length | elbow moment arm |")
        lines.append("|---|---|---|")
        for k, m in enumerate(ARM_MUSCLES):
            lines.append(f"| {m} | {L[:, k].max():.2e} | {MA[:, k].max():.2e} |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(accuracy_report())
