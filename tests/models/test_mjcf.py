"""Every MJCF model compiles and steps 1 s under pseudorandom controls over its control range
without a single MuJoCo warning (the MuJoCo Menagerie model test, applied to the committed
files and to the plants' generated models with perturbed masses)."""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.stats import qmc

from tsfuzzy.models.plants import CartPole, FlexJoint, Tora, TwoLink
from tsfuzzy.models.plants.common import MJCF_DIR

FILES = sorted(Path(MJCF_DIR).glob("*.xml"))
PLANTS = [CartPole, TwoLink, Tora, FlexJoint]


def _step_one_second(model: mujoco.MjModel, seed: int = 0) -> mujoco.MjData:
    """Halton-sequence controls in [ctrlrange] (every physics step), 1 s of simulated time."""
    data = mujoco.MjData(model)
    n = int(round(1.0 / model.opt.timestep))
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    assert np.all(model.actuator_ctrllimited) and np.all(hi > lo), "every actuator needs a control range"
    u = lo + (hi - lo) * qmc.Halton(d=model.nu, seed=seed).random(n)
    for k in range(n):
        data.ctrl[:] = u[k]
        mujoco.mj_step(model, data)
    return data


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number}


def test_every_plant_has_a_committed_file():
    assert sorted(p.stem for p in FILES) == sorted(c.name for c in PLANTS)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.stem)
def test_committed_mjcf_steps_one_second_without_warnings(path):
    model = mujoco.MjModel.from_xml_path(str(path))
    data = _step_one_second(model)
    assert data.time == pytest.approx(1.0)
    assert not _warnings(data), _warnings(data)
    assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))


@pytest.mark.parametrize("cls", PLANTS, ids=lambda c: c.name)
@pytest.mark.parametrize("scale", [0.5, 2.0])
def test_generated_model_with_perturbed_masses_steps_without_warnings(cls, scale):
    """The envs rescale body_mass and body_inertia in place; the perturbed models must step too."""
    plant = cls()
    model = plant.load_model()
    for b in plant.mass_bodies:
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b)
        model.body_mass[i] *= scale
        model.body_inertia[i] *= scale
    data = _step_one_second(model, seed=1)
    assert not _warnings(data), _warnings(data)
    assert model.nq == model.nv == plant.nq and model.nu == plant.n_u
