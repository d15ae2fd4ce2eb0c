"""Grid parsing and application (envs.grid): value syntax, field names, and what each field sets
in the env keywords (one env keyword per field, the table of envs.config)."""
from __future__ import annotations

import numpy as np
import pytest

from tsfuzzy.envs.config import EpisodeConfig, env_kwargs, plant_info
from tsfuzzy.envs.grid import GRID_FIELDS, apply_field, parse_grid, parse_values, validate_grid

TWO_LINK = {"plant": "two_link", "perturbable": ("link1", "link2"), "n_x": 4, "params_fields": ("g", "u1_max")}


@pytest.mark.parametrize("text, values", [
    ("0.8:1.2:5", [0.8, 0.9, 1.0, 1.1, 1.2]), ("0,24,30", [0.0, 24.0, 30.0]), ("2.5", [2.5]),
    (" 1:1:1 ", [1.0]), ("-1e-3,1e3", [-0.001, 1000.0]),
])
def test_parse_values(text, values):
    assert parse_values(text) == pytest.approx(values, rel=1e-15)


@pytest.mark.parametrize("text", ["", "1:2", "1:2:0", "1:2:3:4", "a,b", "1,nan", "inf", "1:2:1.5"])
def test_parse_values_rejects(text):
    with pytest.raises(ValueError, match="grid values"):
        parse_values(text)


def test_parse_grid_fields_and_errors():
    axes = parse_grid(["mass=0.9:1.1:3", "delay=0,0.03", "mass.link2=1.2", "x0.0=0.1", "params.g=9.81",
                       "perturbation.scale.link1=1.1", "noise.std=0.01"])
    assert [a for a, _ in axes] == ["mass", "delay", "mass.link2", "x0.0", "params.g", "perturbation.scale.link1",
                                    "noise.std"]
    with pytest.raises(ValueError, match="use FIELD=lo:hi:n"):
        parse_grid(["mass"])
    with pytest.raises(ValueError, match="given twice"):
        parse_grid(["mass=1", "mass=2"])
    with pytest.raises(ValueError, match="unknown grid field 'speed'") as exc:
        parse_grid(["speed=1,2"])
    assert all(f in str(exc.value) for f in GRID_FIELDS)


def test_apply_field_sets_exactly_one_env_keyword():
    base = {"delay": {"tau": 0.0, "history": 1.0}, "x0": [0.5, 0, -0.5, 0]}
    assert apply_field(base, "delay", 0.024, TWO_LINK)["delay"] == {"tau": 0.024, "history": 1.0}
    assert apply_field(base, "delay", 0.03, TWO_LINK)["delay"]["tau"] == 0.03
    assert apply_field(base, "x0.2", 0.1, TWO_LINK)["x0"] == [0.5, 0, 0.1, 0]
    assert apply_field({}, "x0.1", 0.2, TWO_LINK)["x0"] == [0, 0.2, 0, 0]
    assert apply_field({}, "mass", 1.1, TWO_LINK)["perturbation"] == {"scale": {"link1": 1.1, "link2": 1.1}}
    assert apply_field({}, "mass.link2", 0.9, TWO_LINK)["perturbation"] == {"scale": {"link2": 0.9}}
    assert apply_field({}, "params.g", 9.0, TWO_LINK)["params"] == {"g": 9.0}
    assert apply_field({}, "control_dt", 0.005, TWO_LINK)["control_dt"] == 0.005
    assert apply_field({}, "t_final", 2, TWO_LINK)["t_final"] == 2.0
    assert apply_field({"noise": 0.1}, "noise", 0.2, TWO_LINK)["noise"] == {"std": 0.2}
    assert apply_field({"disturbance": "thesis_5.7.1"}, "disturbance_gain", 2, TWO_LINK)["disturbance"] == \
        {"preset": "thesis_5.7.1", "gain": 2.0}
    assert apply_field({}, "perturbation.scale.link2", 1.3, TWO_LINK)["perturbation"] == {"scale": {"link2": 1.3}}
    assert base == {"delay": {"tau": 0.0, "history": 1.0}, "x0": [0.5, 0, -0.5, 0]}     # copies only


@pytest.mark.parametrize("name, match", [
    ("mass.link3", "no perturbable 'link3'"), ("x0.7", "x0 has 4 entries"), ("x0.a", "must be an integer"),
    ("params.mass", "no parameter 'mass'"), ("disturbance_gain", "needs a disturbance"),
])
def test_apply_field_errors_name_the_field(name, match):
    with pytest.raises(ValueError, match=match):
        apply_field({}, name, 1.0, TWO_LINK)


def test_mass_grid_skips_scheduled_bodies_and_refuses_a_clash():
    """A custom schedule of link2: "mass" scales the unscheduled link1 only; the preset
    thesis_5.7.1 schedules both links, so a scale would clash."""
    kw = apply_field({"perturbation": {"schedule": {"link2": lambda t: 1.0}}}, "mass", 1.1, TWO_LINK)
    assert kw["perturbation"]["scale"] == {"link1": 1.1} and "link2" in kw["perturbation"]["schedule"]
    with pytest.raises(ValueError, match="follow the mass schedule 'thesis_5.7.1'"):
        apply_field({"perturbation": {"schedule": "thesis_5.7.1"}}, "mass", 1.1, TWO_LINK)


def test_validate_grid_builds_the_env_for_every_value():
    cfg = EpisodeConfig("TSFuzzy/TwoLink-v0", t_final=0.1)
    plant = plant_info(cfg.env_id)
    kw = env_kwargs(cfg, plant=plant)
    validate_grid(cfg.env_id, kw, [("delay", [0.0, 0.01])], plant)
    with pytest.raises(ValueError, match=r"grid field delay=0.0005: .*multiple of physics_dt"):
        validate_grid(cfg.env_id, kw, [("delay", [0.0, 0.0005])], plant)
    assert np.isclose(kw["control_dt"], plant["physics_dt"])             # the testbed's default
