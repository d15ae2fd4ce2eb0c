"""The seeds' plants: parameters, analytic equations of motion and (rigid bodies) MJCF.

Rigid-body plants (simulated by MuJoCo): :class:`CartPole` (thesis eq. 2.47/3.58/4.81),
:class:`TwoLink` (thesis eq. 3.52, seed 003 eq. 1), :class:`Tora` (thesis eq. 2.52),
:class:`FlexJoint` (seed 001 eq. 17-22).  ODE plants: :class:`Lee4` (thesis eq. 4.30),
:class:`Buck` (thesis eq. 2.50).
"""

from .buck import Buck, BuckParams
from .cartpole import CartPole, CartPoleParams
from .common import MujocoPlant, OdePlant, Plant, write_mjcf_files
from .flexjoint import FlexJoint, FlexJointParams
from .lee4 import Lee4, Lee4Params
from .tora import Tora, ToraParams
from .two_link import TwoLink, TwoLinkParams

#: Plant classes by name.
PLANTS = {cls.name: cls for cls in (CartPole, TwoLink, Tora, FlexJoint, Lee4, Buck)}

#: The rigid-body plants whose generated MJCF is also committed under models/mjcf/.
MUJOCO_PLANTS = (CartPole, TwoLink, Tora, FlexJoint)

__all__ = [
    "Buck", "BuckParams", "CartPole", "CartPoleParams", "FlexJoint", "FlexJointParams",
    "Lee4", "Lee4Params", "MujocoPlant", "OdePlant", "Plant", "Tora", "ToraParams",
    "TwoLink", "TwoLinkParams", "PLANTS", "MUJOCO_PLANTS", "regenerate_mjcf", "write_mjcf_files",
]


def regenerate_mjcf() -> None:
    """Rewrite models/mjcf/*.xml from the generators (nominal parameters)."""
    for path in write_mjcf_files([cls() for cls in MUJOCO_PLANTS]):
        print(path)
