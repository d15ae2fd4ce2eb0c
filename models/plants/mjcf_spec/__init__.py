"""A plant from any MJCF file: the plant spec (``tsfuzzy-plant/1``) and :class:`MjcfPlant`.

A *plant spec* says everything the testbed needs to know about a MuJoCo model it did not write:

==================  ==========================================================================
field               meaning
==================  ==========================================================================
``mjcf``            the MJCF file (absolute, or relative to the spec file)
``state``           the design's state: ``"q:JOINT"`` (position of a hinge/slide joint) and
                    ``"v:JOINT"`` (its velocity), in the order of the model's state vector;
                    optionally mapped, ``x = T [entries]`` (``state_map``, invertible)
``extras``          simulated states after the design's (raw entries): ``"auto"`` (default:
                    every other hinge/slide dof, position then velocity, in joint order) or a
                    list (``[]``: none; an unlisted unactuated dof then moves unobserved)
``inputs``          actuator names; u = ``ctrl`` (MuJoCo applies the gear)
``operating_point`` ``{"x": [...], "u": [...]}``: the equilibrium the design is about (checked:
                    the residual max |x'| must be below 1e-6); the episode's default x(0)
``control_dt``      control period, s (zero-order hold; a multiple of ``physics_dt``)
``physics_dt``      physics step, s (default: the MJCF's ``timestep``)
``domain``          ``(n, 2)`` operating domain of the state (``null`` entries: unbounded;
                    default: the joint ranges of limited joints, else unbounded)
``input_limits``    ``(m, 2)`` action bounds (default: the actuators' ``ctrlrange``)
``mass_bodies``     bodies whose mass (and inertia) a perturbation may scale (default: every
                    body with a positive mass)
``t_final``         default episode length, s
``camera``          camera for ``render()`` (default: MuJoCo's free camera)
==================  ==========================================================================

The full simulated state is ``x_full = [x, extras] = S [qpos; qvel]`` (:attr:`MjcfPlant.S`, of
full row rank; coordinates it does not observe are reset to ``qpos0`` and zero velocity).
Every user error is a one-line ``ValueError`` naming the value: an MJCF that does not load,
names that do not exist in it, a free or ball joint in the state, a model without actuators, a
state and extras that do not cover the actuated dofs, an operating point that is not an
equilibrium (with its residual), a control period that is not a multiple of the timestep.

This module imports ``mujoco`` only when a plant is built.  Modules: ``spec`` (the spec and its
file), ``plant`` (:class:`MjcfPlant`).
"""
from .plant import MjcfParams, MjcfPlant, equilibrium_residual, full_derivative  # noqa: F401
from .spec import PLANT_FORMAT, PlantSpec, is_plant_spec_file, load_plant_spec

__all__ = ["PlantSpec", "MjcfPlant", "MjcfParams", "PLANT_FORMAT", "load_plant_spec", "is_plant_spec_file",
           "equilibrium_residual"]
