"""Two fuzzy sets with identical parameters: a clear ValueError naming them (issue 13, item 10)."""
import json

import pytest

from tsfuzzy.models.fuzzy import Premise, RuleBase, Triangular
from tsfuzzy.models.library import get_model
from tsfuzzy.models.ts_model import TSModel


def test_identical_sets_are_a_value_error_naming_them():
    with pytest.raises(ValueError, match="sets 'a' and 'b' are identical"):
        Premise("x1", 0, {"a": Triangular(None, 0.0, 1.0), "b": Triangular(None, 0.0, 1.0)})
    # distinct parameters are fine, and so is one set shared by several rules (on another premise's
    # different sets: the same antecedent twice is refused, tests/models/test_fuzzy.py)
    p = Premise("x1", 0, {"a": Triangular(None, 0.0, 1.0), "b": Triangular(0.0, 1.0, None)})
    q = Premise("x2", 1, {"c": Triangular(None, 0.0, 1.0), "d": Triangular(0.0, 1.0, None)})
    rb = RuleBase((p, q), ({"x1": "a", "x2": "c"}, {"x1": "b"}, {"x1": "a", "x2": "d"}))
    assert rb.n_rules == 3


def test_model_file_with_identical_sets_names_the_file(tmp_path):
    d = get_model("pendulum_2rule").to_dict()
    prem = d["rule_base"]["premises"][0]
    names = list(prem["sets"])
    prem["sets"][names[1]] = prem["sets"][names[0]]
    path = tmp_path / "dup.json"
    path.write_text(json.dumps(d))
    with pytest.raises(ValueError, match=f"model file '{path}'.*identical"):
        TSModel.load(path)
