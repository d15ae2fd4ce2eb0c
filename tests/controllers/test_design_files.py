"""Design files: standard JSON (no bare NaN/Infinity) and tamper evidence (issue 13, items 9 and 13)."""
import json

import numpy as np
import pytest

from tsfuzzy.controllers.lmi import DesignResult, stabilize
from tsfuzzy.models.library import get_model


def _strict_loads(text):
    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")
    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def design():
    return stabilize(get_model("pendulum_2rule"))


def test_design_and_model_files_are_standard_json_and_round_trip(design, tmp_path):
    d = design.to_dict()
    d["bound"]["probe_nan"] = float("nan")        # what stabilize's "value" used to carry
    d["bound"]["probe_inf"] = float("-inf")
    from tsfuzzy.controllers.lmi.result import design_digest
    d["integrity"] = design_digest(d)
    path = tmp_path / "d.json"
    from tsfuzzy.models.ts_model import dumps_json
    path.write_text(dumps_json(d))
    raw = _strict_loads(path.read_text())        # a strict parser accepts it
    assert raw["bound"]["probe_nan"] == "NaN" and raw["bound"]["probe_inf"] == "-Infinity"
    back = DesignResult.load(path)
    assert np.isnan(back.bound["probe_nan"]) and back.bound["probe_inf"] == -np.inf
    np.testing.assert_array_equal(back.gains["K"], design.gains["K"])
    # model files too (the manipulator's domain and shoulders hold infinities)
    m = get_model("two_link_9rule")
    mp = m.save(tmp_path / "m.json")
    _strict_loads(mp.read_text())
    assert type(m).load(mp).to_dict() == m.to_dict()


def test_old_files_with_bare_literals_still_load(design, tmp_path):
    path = tmp_path / "old.json"
    path.write_text(json.dumps(design.to_dict()))   # Python's json writes bare NaN
    assert DesignResult.load(path).verified


@pytest.mark.parametrize("edit", ["gains", "passed", "drop_fingerprint", "drop_integrity"])
def test_edited_design_files_are_refused(design, tmp_path, edit):
    d = design.to_dict()
    if edit == "gains":
        d["gains"]["K"] = (1e6 * np.ones_like(design.gains["K"])).tolist()
    elif edit == "passed":
        d["verification"]["checks"][0]["passed"] = not d["verification"]["checks"][0]["passed"]
    elif edit == "drop_fingerprint":
        del d["model_fingerprint"]
    else:
        del d["integrity"]
    path = tmp_path / f"{edit}.json"
    path.write_text(json.dumps(d))
    match = {"gains": "modified after it was verified", "passed": "modified after it was verified",
             "drop_fingerprint": "no model fingerprint", "drop_integrity": "no integrity hash"}[edit]
    with pytest.raises(ValueError, match=match) as exc:
        DesignResult.load(path)
    assert str(path) in str(exc.value)               # the message names the file
    loaded = DesignResult.load(path, trust=True)     # the explicit escape hatch
    assert loaded.model.name == design.model.name
