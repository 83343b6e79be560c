"""The bad-input catalogue (tests/catalogue.py), part "elastic tendons in inverse studies" (issue 15): ``tendon =
"elastic"`` where static optimisation with elastic tendons is not defined, and round trips from inverse studies a
forward run does not simulate.

Each case copies the robots it needs, makes its edits, runs one command line and checks exit code 2, one line on
stderr naming the file, the item and the fix, and a file system left as it was.
"""

from __future__ import annotations

import pytest

from tests.test_bad_inputs_studies import WALK, Case, run

pytestmark = pytest.mark.catalogue

BODY = "robots/whole_body/walk.toml"
SO_ELASTIC = "robots/arm26/so_elastic.toml"
ELASTIC = ('muscles = "muscles.toml"\n', 'muscles = "muscles.toml"\ntendon = "elastic"\n')
THESIS_SEMANTICS = ('\nsemantics = "opensim"', '\nsemantics = "thesis"')      # the key, not the comment
TRIP = "robots/arm26/round_trip_elastic.toml"

CASES = [
    Case("elastic/a thesis muscle set", ("lower_limb", "gait2392"), ((WALK, *ELASTIC),),
         run(WALK), ("walk.toml", "tendon", "Thelen2003", 'model = "thelen2003"')),
    Case("elastic/without muscles", ("arm26",), ((SO_ELASTIC, 'muscles = "muscles.toml"\n', ""),),
         run(SO_ELASTIC), ("so_elastic.toml", "tendon", "need muscles", "muscles =")),
    Case("elastic/OpenSim's semantics", ("whole_body", "gait2392"), ((BODY, *ELASTIC),),
         run(BODY), ("walk.toml", "optimization.semantics", "keeps every tendon rigid", 'semantics = "thesis"')),
    Case("elastic/physiological = false", ("whole_body", "gait2392"),
         ((BODY, *ELASTIC), (BODY, *THESIS_SEMANTICS), (BODY, "physiological = true", "physiological = false")),
         run(BODY), ("walk.toml", "optimization.physiological", "elastic tendons", "physiological = true")),
    Case("elastic/fatigue", ("whole_body", "gait2392"),
         ((BODY, *ELASTIC), (BODY, *THESIS_SEMANTICS), (BODY, "\n[optimization]", "\n[fatigue]\nenabled = true\n\n"
                                                                                 "[optimization]")),
         run(BODY), ("walk.toml", "fatigue.enabled", "elastic tendons", "enabled = false")),
    Case("elastic/tendon misspelt", ("arm26",), ((SO_ELASTIC, '\ntendon = "elastic"', '\ntendon = "elastik"'),),
         run(SO_ELASTIC), ("so_elastic.toml", "tendon", "did you mean 'elastic'")),
    Case("round trip/a thelen2003 set with rigid tendons", ("arm26",),
         ((SO_ELASTIC, '\ntendon = "elastic"', '\ntendon = "rigid"'),
          (TRIP, 'results = "../../results/arm26_so_elastic"', 'results = "."')),
         run(TRIP), ("round_trip_elastic.toml", "inverse.study", "rigid tendons", 'tendon = "elastic"')),
]


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_a_bad_elastic_tendon_input_is_refused_in_one_line_and_changes_nothing(workspace, case):
    result = workspace.run(*case.prepare(workspace))
    result.refused(2, *case.fragments)
    workspace.unchanged()
