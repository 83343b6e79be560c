"""A run reads its files once: the URDF and the muscle set are parsed once per study run."""

import tomllib

from pipeline.multibody import natural_coordinates
from pipeline.musculoskeletal import muscle_set
from pipeline.studies import plots, run_study
from pipeline.studies.study_file import load_study
from tests.conftest import ROBOTS


def test_a_run_parses_its_urdf_and_its_muscle_set_once(tmp_path, monkeypatch):
    study = load_study(ROBOTS / "lower_limb" / "walk_nonphysiological.toml")
    urdfs, documents = [], []
    read_urdf, loads = natural_coordinates.read_urdf, tomllib.loads
    monkeypatch.setattr(natural_coordinates, "read_urdf", lambda path: urdfs.append(path) or read_urdf(path))
    monkeypatch.setattr(muscle_set.tomllib, "loads", lambda text: documents.append(len(text)) or loads(text))
    with plots.figures_skipped():
        run_study(study, tmp_path)
    assert len(urdfs) == 1
    assert documents == [len((ROBOTS / "lower_limb" / "muscles.toml").read_text())]
