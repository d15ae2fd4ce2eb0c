"""The committed MJCF files (models/mjcf/*.xml, for viewers) are exactly what the plants'
generators produce at nominal parameters (``models.plants.regenerate_mjcf()`` rewrites them), and
the compiled models agree field by field."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from tsfuzzy.models.plants import MUJOCO_PLANTS
from tsfuzzy.models.plants.common import MJCF_DIR


@pytest.mark.parametrize("cls", MUJOCO_PLANTS, ids=lambda c: c.name)
def test_committed_file_is_the_generator_output(cls):
    plant = cls()
    path = MJCF_DIR / f"{plant.name}.xml"
    assert path.read_text() == plant.mjcf(), f"{path} is stale: run models.plants.regenerate_mjcf()"
    a = mujoco.MjModel.from_xml_path(str(path))
    b = plant.load_model()
    for field in ("body_mass", "body_inertia", "body_pos", "jnt_axis", "actuator_gear", "actuator_ctrlrange",
                  "geom_size"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert a.opt.timestep == b.opt.timestep and np.array_equal(a.opt.gravity, b.opt.gravity)
