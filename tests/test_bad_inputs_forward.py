"""Forward studies that cannot give a result: an integration that fails is a solver failure (exit 3,
nothing written), and a motion along which a rigid tendon becomes as long as its path is refused
(exit 2), as the inverse studies refuse it at set-up."""

from pipeline.errors import EXIT_BAD_INPUT, EXIT_SOLVER_FAILURE
from pipeline.studies import forward


def test_an_integration_that_fails_exits_3_and_writes_nothing(workspace, monkeypatch):
    study = workspace.robot("verification_rig") / "cardioid.toml"

    def integrator_gives_up(*args, **kwargs):
        raise RuntimeError("integration failed at t = 0.3 s: Required step size is less than spacing between numbers.")

    monkeypatch.setattr(forward, "muscle_forward_dynamics", integrator_gives_up)
    result = workspace.run("run", study, "--out", workspace.root / "out")
    result.refused(EXIT_SOLVER_FAILURE, "cardioid.toml", "integrator", "t = 0.3 s", "rtol")
    workspace.unchanged()


def test_a_tendon_that_becomes_as_long_as_its_path_during_the_motion_is_refused(workspace):
    # with no activation the rod falls from 1.7 rad under gravity and mY's path, 0.178 m at the start,
    # shortens below a 0.16 m tendon (its fiber starts at 0.018 m: the set-up check lets it through)
    rig = workspace.robot("verification_rig")
    workspace.edit(rig / "muscles.toml", "tendon_length = 0.096", "tendon_length = 0.16")
    (rig / "rest.csv").write_text("time,mX,mY\n0.0,0.0,0.0\n1.4,0.0,0.0\n")
    workspace.edit(rig / "cardioid.toml", 'file = "activations.act"', 'file = "rest.csv"')
    result = workspace.run("run", rig / "cardioid.toml", "--out", workspace.root / "out")
    result.refused(EXIT_BAD_INPUT, "muscles.toml", "muscle 'mY'", "tendon_length", "rigid tendon cannot be slack")
    workspace.unchanged()
