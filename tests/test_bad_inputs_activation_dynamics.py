"""The bad-input catalogue (tests/catalogue.py), part "activation dynamics" (issue 17): the keys of
Modified Static Optimization in an inverse study (``[optimization] activation_dynamics``,
``initial_activation``, ``tau_rise``, ``tau_fall``) and of a forward study's round trip (``[inverse]``).

Each case copies the robots it needs, makes its edits, runs one command line and checks exit code 2,
one line on stderr naming the file, the item and the fix, and a file system left as it was.
"""

from __future__ import annotations

import pytest

from pipeline.musculoskeletal.muscle_set import load_muscle_set
from tests.conftest import ROBOTS
from tests.test_activation_dynamics import ARM26_ELBOW_AT_90
from tests.test_bad_inputs_studies import HOLD, Case, hold, run

pytestmark = pytest.mark.catalogue

ARM26_STUDY = "robots/arm26/hold.toml"
ARM26_HOLD = ARM26_ELBOW_AT_90 + """[optimization]
activation_dynamics = true
"""


def optimization(lines: str) -> tuple:
    """The hold with ``lines`` added at the top of its [optimization] table."""
    return hold((HOLD, "[optimization]\n", "[optimization]\n" + lines + "\n"))


CASES = [
    Case("mso/initial_activation without activation_dynamics", ("upper_limb",),
         optimization("initial_activation = 0.1"),
         run(HOLD), ("hold_150N.toml", "optimization.initial_activation", "activation_dynamics = true")),
    Case("mso/initial_activation above 1", ("upper_limb",),
         optimization("activation_dynamics = true\ninitial_activation = 1.5"),
         run(HOLD), ("hold_150N.toml", "optimization.initial_activation", "1.5")),
    Case("mso/activation_dynamics not a boolean", ("upper_limb",), optimization('activation_dynamics = "yes"'),
         run(HOLD), ("hold_150N.toml", "optimization.activation_dynamics", "true")),
    Case("mso/activation_dynamics misspelt", ("upper_limb",), optimization("activation_dynamic = true"),
         run(HOLD), ("hold_150N.toml", "activation_dynamic", "activation_dynamics")),
    Case("mso/tau_rise zero", ("upper_limb",), optimization("tau_rise = 0.0"),
         run(HOLD), ("hold_150N.toml", "optimization.tau_rise", "0")),
    Case("mso/tau_rise longer than tau_fall", ("upper_limb",), optimization("tau_rise = 0.1\ntau_fall = 0.05"),
         run(HOLD), ("hold_150N.toml", "optimization.tau_rise", "0.1 s", "tau_fall")),
    Case("mso/tau_rise longer than the default tau_fall", ("upper_limb",), optimization("tau_rise = 0.08"),
         run(HOLD), ("hold_150N.toml", "optimization.tau_rise", "0.08 s", "0.05 s")),
    Case("mso/tau_fall negative", ("upper_limb",), optimization("tau_fall = -0.05"),
         run(HOLD), ("hold_150N.toml", "optimization.tau_fall", "-0.05")),
    Case("mso/activation_dynamics without muscles", ("upper_limb",),
         hold((HOLD, 'muscles = "muscles.toml"\n', ""), (HOLD, "[optimization]\n",
                                                        "[optimization]\nactivation_dynamics = true\n")),
         run(HOLD), ("hold_150N.toml", "optimization.activation_dynamics", "needs muscles", "muscles =")),
    Case("mso/tau_rise with a thelen2003 muscle set", ("arm26",),
         ((ARM26_STUDY, None, ARM26_HOLD + "tau_rise = 0.02\n"),),
         run(ARM26_STUDY), ("hold.toml", "optimization.tau_rise", "thelen2003", "activation_time_constant")),
]

TRIP = "robots/upper_limb/flexion_extension_round_trip.toml"
ARM_NAMES = load_muscle_set(ROBOTS / "upper_limb" / "muscles.toml").names
RESULTS = 'results = "../../results/upper_limb_flexion_extension"'


def trip(*edits) -> tuple:
    """The round trip, its results folder the limb's own (which exists and holds no results)."""
    return ((TRIP, RESULTS, 'results = "."'),) + edits


CASES += [
    Case("round trip/results folder not found", ("upper_limb",), (),
         run(TRIP), ("flexion_extension_round_trip.toml", "inverse.results", "folder not found",
                     "run the inverse study first")),
    Case("round trip/results folder without muscles.csv", ("upper_limb",), trip(),
         run(TRIP), ("flexion_extension_round_trip.toml", "inverse.results", "no muscles.csv",
                     "flexion_extension.toml")),
    Case("round trip/results of another run", ("upper_limb",),
         trip(("robots/upper_limb/muscles.csv", None, "time,BIClong.activation\n0.0,0.1\n0.01,0.1\n")),
         run(TRIP), ("flexion_extension_round_trip.toml", "inverse.results", "does not hold the frames",
                     "2 rows, 401 frames", "run flexion_extension.toml again")),
    Case("round trip/results without excitations", ("upper_limb",),
         trip(("robots/upper_limb/muscles.csv", None,
               "time," + ",".join(f"{m}.activation" for m in ARM_NAMES) + "\n"
               + "".join(f"{k / 100:.2f}," + ",".join(["0.1"] * len(ARM_NAMES)) + "\n" for k in range(401)))),
         run(TRIP), ("flexion_extension_round_trip.toml", "inverse.results", "no column 'BIClong.excitation'",
                     "again into that folder")),
    Case("round trip/a key the inverse study gives", ("upper_limb",),
         trip((TRIP, 'analysis = "forward"', 'analysis = "forward"\nurdf = "upper_limb.urdf"')),
         run(TRIP), ("flexion_extension_round_trip.toml", "urdf", "round trip", "remove 'urdf'")),
    Case("round trip/the study is not an inverse study", ("upper_limb", "verification_rig"),
         trip((TRIP, 'study = "flexion_extension.toml"', 'study = "../verification_rig/cardioid.toml"')),
         run(TRIP), ("flexion_extension_round_trip.toml", "inverse.study", "not an inverse study",
                     'analysis = "inverse"')),
    Case("round trip/use misspelt", ("upper_limb",), trip((TRIP, 'use = "excitation"', 'use = "excitations"')),
         run(TRIP), ("flexion_extension_round_trip.toml", "inverse.use", "excitation")),
    Case("round trip/end before start", ("upper_limb",),
         trip((TRIP, 'use = "excitation"', 'use = "excitation"\nstart = 1.0\nend = 0.5')),
         run(TRIP), ("flexion_extension_round_trip.toml", "inverse.end", "after start")),
    Case("forward without [inverse] and without urdf", ("upper_limb",),
         ((TRIP, None, 'analysis = "forward"\nmuscles = "muscles.toml"\n'),),
         run(TRIP), ("flexion_extension_round_trip.toml", "urdf", "missing", "[inverse]")),
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_a_bad_activation_dynamics_input_is_refused_in_one_line_and_changes_nothing(workspace, case):
    result = workspace.run(*case.prepare(workspace))
    result.refused(2, *case.fragments)
    workspace.unchanged()
