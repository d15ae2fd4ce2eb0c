"""The deprecated spellings (envs/config.py module table): one explicit test per alias that it
still works, warns (DeprecationWarning) and gives the same result as the new name.  Everywhere
else the tests use the new names; pyproject's filterwarnings turns the project's own
DeprecationWarnings into errors so that the old names cannot creep back."""
from __future__ import annotations

import argparse

import pytest

from tsfuzzy.envs.cli import add_env_arg, add_episode_args, config_from_args
from tsfuzzy.envs.config import RENAMED, EpisodeConfig, env_kwargs, plant_info
from tsfuzzy.envs.grid import GRID_ALIASES, apply_field, parse_grid

ENV = "TSFuzzy/TwoLink-v0"

#: old EpisodeConfig field -> (value in the old unit, the new field's value)
CONFIG_CASES = {"delay_ms": (24.0, 0.024), "noise_std": (0.01, 0.01), "duration": (0.5, 0.5),
                "control_dt_ms": (5.0, 0.005), "physics_dt_ms": (0.5, 0.0005)}


def test_every_renamed_field_has_a_case():
    assert set(CONFIG_CASES) == set(RENAMED)


@pytest.mark.parametrize("old", sorted(CONFIG_CASES))
def test_episode_config_alias_warns_and_equals_the_new_field(old):
    v_old, v_new = CONFIG_CASES[old]
    new = RENAMED[old][0]
    with pytest.warns(DeprecationWarning, match=rf"EpisodeConfig\({old}=\.\.\.\) is deprecated: use {new}="):
        cfg_old = EpisodeConfig(ENV, **{old: v_old})
    cfg_new = EpisodeConfig(ENV, **{new: v_new})
    assert cfg_old == cfg_new
    assert getattr(cfg_old, old) == pytest.approx(v_old, rel=1e-15)      # read back as a property
    plant = plant_info(ENV)
    assert env_kwargs(cfg_old, plant=plant) == env_kwargs(cfg_new, plant=plant)


#: old CLI flag -> (its argument, the new flag and its argument)
FLAG_CASES = {"--delay-ms": ("24", "--delay", "0.024"), "--noise-std": ("0.01", "--noise", "0.01"),
              "--duration": ("0.5", "--t-final", "0.5"), "--control-dt-ms": ("5", "--control-dt", "0.005"),
              "--physics-dt-ms": ("0.5", "--physics-dt", "0.0005")}


def _parser():
    p = argparse.ArgumentParser()
    add_env_arg(p)
    add_episode_args(p)
    return p


@pytest.mark.parametrize("old", sorted(FLAG_CASES))
def test_cli_flag_alias_warns_and_gives_the_new_flags_config(old):
    p = _parser()
    v_old, new, v_new = FLAG_CASES[old]
    with pytest.warns(DeprecationWarning, match=rf"{old} is deprecated: use {new}"):
        cfg_old = config_from_args(p.parse_args([ENV, old, v_old]))
    cfg_new = config_from_args(p.parse_args([ENV, new, v_new]))
    assert cfg_old == cfg_new


#: old grid field -> (its value, the new field and its value)
GRID_CASES = {"delay_ms": (24.0, "delay", 0.024), "noise_std": (0.2, "noise", 0.2),
              "duration": (2.0, "t_final", 2.0), "control_dt_ms": (5.0, "control_dt", 0.005),
              "param.g": (9.0, "params.g", 9.0)}


def test_every_grid_alias_has_a_case():
    assert {k if k != "param.g" else "param.<name>" for k in GRID_CASES} == set(GRID_ALIASES)


@pytest.mark.parametrize("old", sorted(GRID_CASES))
def test_grid_alias_warns_and_sets_what_the_new_field_sets(old):
    v_old, new, v_new = GRID_CASES[old]
    with pytest.warns(DeprecationWarning, match=rf"grid field {old!r} is deprecated: use"):
        axes = parse_grid([f"{old}={v_old:g}"])
    assert axes == [(old, [v_old])]                    # the column keeps the name given
    plant = plant_info(ENV)
    base = {"delay": {"tau": 0.0, "history": 1.0}, "noise": 0.1}
    assert apply_field(base, old, v_old, plant) == apply_field(base, new, v_new, plant)


def test_margin_and_worst_case_searches_warn_on_delay_ms_and_search_in_its_unit():
    """``delay_ms`` in a margin search or a worst-case box warns like the grid field, and still
    searches in ms: the same lattice as ``delay`` in s, scaled by 1e3."""
    from tsfuzzy.envs.margins import margin, worst_case

    class Probe:
        physics_dt = 1e-3

        def __call__(self, points):
            tau = [p.get("delay", p.get("delay_ms", 0.0) / 1e3) for p in points]
            return [{"converged": t <= 0.0105, "diverged": False, "cost_J": t} for t in tau]

    with pytest.warns(DeprecationWarning, match="grid field 'delay_ms' is deprecated"):
        old = margin(Probe(), "delay_ms", 0.0, 20.0, criterion="converged")
    new = margin(Probe(), "delay", 0.0, 0.02, criterion="converged")
    assert tuple(old.bracket) == (10.0, 11.0) and tuple(new.bracket) == pytest.approx((0.010, 0.011))
    with pytest.warns(DeprecationWarning, match="grid field 'delay_ms' is deprecated"):
        worst_case(Probe(), {"delay_ms": (0.0, 10.0)}, performance="cost_J", mesh=2, levels=0)
