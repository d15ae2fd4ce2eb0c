"""TSFuzzy/MJCF-v0: a plant from any MJCF file (models.plants.mjcf_spec, envs.mjcf_env).

The MJCF plant env on the project's own cart-pole MJCF equals TSFuzzy/CartPole-v0 step for step
(states, observations and rewards bit for bit) under the same actions, perturbations, schedules,
disturbances, noise and delay; every bad plant spec of issue 18 is one line naming the value,
exit status 2, through the scripts."""
from __future__ import annotations

import importlib
import json
import math
from pathlib import Path

import numpy as np
import pytest

from tsfuzzy import envs
from tsfuzzy.envs import presets
from tsfuzzy.models.plants.cartpole import CartPole

ROOT = Path(__file__).resolve().parents[2]


def cartpole_spec(tmp_path, **changes) -> dict:
    """The project's cart-pole MJCF (generated now, so it follows the plant module) with
    TSFuzzy/CartPole-v0's layout."""
    xml = tmp_path / "cartpole.xml"
    xml.write_text(CartPole().mjcf())
    spec = {"format": "tsfuzzy-plant/1", "mjcf": str(xml), "state": ["q:hinge", "v:hinge"],
            "extras": ["q:slider", "v:slider"], "inputs": ["force"], "control_dt": 0.005, "physics_dt": 0.001,
            "domain": CartPole().domain.tolist(), "t_final": 20.0}
    spec.update(changes)
    return spec


SETUPS = {
    "nominal": {},
    "mass and delay": dict(perturbation={"scale": {"pole": 1.3, "cart": 0.9}}, delay=0.012),
    "schedule, state disturbance, noise, delay": dict(
        perturbation={"schedule": {"pole": presets._pole_2_5_1, "cart": presets._cart_2_5_1}}, delay=0.003,
        disturbance={"signal": presets.pole_disturbance_4_5_2, "entry": "state", "D": [[0.0], [1.0]]}, noise=0.01),
    "input disturbance, reference": dict(disturbance={"signal": lambda t: 20 * np.sin(3 * t), "entry": "input"},
                                         reference="eq2.49"),
}


@pytest.mark.parametrize("setup", sorted(SETUPS))
def test_mjcf_plant_equals_cartpole_step_for_step(tmp_path, setup):
    kw = SETUPS[setup]
    a = envs.make_env("TSFuzzy/CartPole-v0", init_noise=0.02, **kw).unwrapped
    b = envs.make_env("TSFuzzy/MJCF-v0", plant=cartpole_spec(tmp_path), init_noise=0.02, **kw).unwrapped
    assert b.plant.name == "mjcf:cartpole" and b.perturbable == ("cart", "pole")
    oa, ia = a.reset(seed=3)
    ob, ib = b.reset(seed=3)
    np.testing.assert_array_equal(oa, ob)
    rng = np.random.default_rng(0)
    steps = 0
    for _ in range(300):
        u = rng.uniform(-40, 40, 1)
        ra, rb = a.step(u), b.step(u)
        steps += 1
        assert np.abs(ra[4]["x"] - rb[4]["x"]).max() <= 1e-12            # the tolerance; in fact 0
        np.testing.assert_array_equal(ra[0], rb[0])
        assert ra[1] == rb[1] and ra[2] == rb[2] and ra[4]["masses"] == rb[4]["masses"]
        np.testing.assert_array_equal(ra[4]["u"], rb[4]["u"])
        if ra[2]:
            break
    assert steps >= 20
    a.close(), b.close()


def test_vector_env_on_a_plant_spec_equals_the_single_env(tmp_path):
    from tsfuzzy.envs.vector import TSFuzzyVectorEnv, run_episodes

    spec = tmp_path / "cp.plant.json"
    spec.write_text(json.dumps(cartpole_spec(tmp_path, t_final=0.3)))
    pol = lambda o: np.array([60.0 * o[0] + 10.0 * o[1]])  # noqa: E731
    per = [{}, {"delay": 0.01, "perturbation": {"scale": {"pole": 1.2}}}]
    venv = TSFuzzyVectorEnv(str(spec), 2, per_env=per, x0=[0.1, 0.0])
    _, trajs = run_episodes(venv, None, pol, seeds=[0, 1])
    for i, p in enumerate(per):
        single = envs.run_episode(envs.make_env(str(spec), x0=[0.1, 0.0], init_noise=0.01, **p), pol, seed=i)
        np.testing.assert_array_equal(trajs[i]["x"], single["x"])
        np.testing.assert_array_equal(trajs[i]["u"], single["u"])


def test_defaults_come_from_the_spec_and_the_operating_point(tmp_path):
    """x(0) = the operating point, dt = the spec's control period, the TimeLimit at its horizon."""
    xml = tmp_path / "pend.xml"
    xml.write_text(PENDULUM)
    spec = {"mjcf": str(xml), "state": ["q:hinge", "v:hinge"], "inputs": ["tau"], "control_dt": 0.004,
            "operating_point": {"x": [0.0, 0.0], "u": [0.0]}, "t_final": 2.0}
    env = envs.make_env("TSFuzzy/MJCF-v0", plant=spec, init_noise=0.0)
    u = env.unwrapped
    assert (u.dt, u.control_dt, u.physics_dt, u.frame_skip, u.max_steps) == (0.004, 0.004, 0.002, 2, 500)
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs, [0.0, 0.0])
    assert u.action_space.low.tolist() == [-5.0] and u.action_space.high.tolist() == [5.0]   # ctrlrange
    assert u.plant.state_units == ("rad", "rad/s") and u.plant.input_units == ("ctrl",)
    tr = envs.run_episode(env, lambda o: np.zeros(1), seed=0)
    assert tr["steps"] == 500 and tr["termination"] == ""                # the upright rest is an equilibrium
    env.close()


#: an inverted point-mass pendulum on a hinge: J = m l^2 + I_yy, torque motor (gear 2)
PENDULUM = """<mujoco model="pend">
  <option timestep="0.002" gravity="0 0 -9.81" integrator="Euler"><flag contact="disable"/></option>
  <worldbody>
    <body name="arm">
      <joint name="hinge" type="hinge" axis="0 1 0" damping="0"/>
      <inertial pos="0 0 0.5" mass="2" diaginertia="0.01 0.01 0.01"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.02" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator><motor name="tau" joint="hinge" gear="2" ctrlrange="-5 5"/></actuator>
</mujoco>
"""

FREE_BALL = """<mujoco>
  <worldbody>
    <body name="ball_body"><joint name="ball" type="ball"/><geom type="sphere" size="0.1"/></body>
    <body name="box" pos="1 0 0"><freejoint name="root"/><geom type="box" size="0.1 0.1 0.1"/></body>
    <body name="arm" pos="2 0 0"><joint name="hinge" type="hinge"/>
      <geom type="capsule" fromto="0 0 0 0 0 1" size="0.05"/></body>
  </worldbody>
  <actuator><motor name="m" joint="hinge"/></actuator>
</mujoco>
"""

NO_ACTUATORS = """<mujoco><worldbody><body name="arm"><joint name="hinge" type="hinge"/>
  <geom type="capsule" fromto="0 0 0 0 0 1" size="0.05"/></body></worldbody></mujoco>
"""


def _bad_specs(tmp_path) -> list[tuple[dict, str]]:
    (tmp_path / "broken.xml").write_text("<mujoco><worldbody><body></mujoco>")
    (tmp_path / "fb.xml").write_text(FREE_BALL)
    (tmp_path / "noact.xml").write_text(NO_ACTUATORS)
    (tmp_path / "pend.xml").write_text(PENDULUM)
    cp = cartpole_spec(tmp_path)
    pend = {"mjcf": str(tmp_path / "pend.xml"), "state": ["q:hinge", "v:hinge"], "inputs": ["tau"]}
    return [
        ({**pend, "mjcf": str(tmp_path / "broken.xml")}, "broken.xml' could not be loaded"),
        ({**pend, "mjcf": str(tmp_path / "missing.xml")}, "missing.xml' does not exist"),
        ({**cp, "state": ["q:hnge", "v:hinge"]}, "unknown joint 'hnge'"),
        ({**cp, "inputs": ["motor"]}, "unknown actuator 'motor'"),
        ({**cp, "mass_bodies": ["pole", "wheel"]}, "unknown body 'wheel'"),
        ({"mjcf": str(tmp_path / "fb.xml"), "state": ["q:root", "v:hinge"], "inputs": ["m"]},
         "joint 'root' is a free joint"),
        ({"mjcf": str(tmp_path / "fb.xml"), "state": ["q:ball", "v:hinge"], "inputs": ["m"]},
         "joint 'ball' is a ball joint"),
        ({"mjcf": str(tmp_path / "noact.xml"), "state": ["q:hinge", "v:hinge"], "inputs": []}, "has no actuators"),
        ({**cp, "extras": []}, "does not cover the dof of joint 'slider' that actuator 'force' drives"),
        ({**pend, "operating_point": {"x": [0.3, 0.0], "u": [0.0]}},
         f"not an equilibrium: residual max |x'| = {2 * 9.81 * 0.5 * math.sin(0.3) / 0.51:.3g} (at d/dt v:hinge"),
        ({**cp, "control_dt": 0.0025}, "control_dt 0.0025 s is not a multiple of the physics_dt 0.001 s"),
        ({**pend, "control_dt": 0.003}, "control_dt 0.003 s is not a multiple of the MJCF timestep 0.002 s"),
    ]


def _run_script(name, argv, capsys):
    from tsfuzzy.controllers.cli import user_errors

    mod = importlib.import_module(f"tsfuzzy.scripts.{name}")
    with pytest.raises(SystemExit) as exc:
        mod.run_main(lambda: mod.main(argv), user_errors())
    return exc.value.code, capsys.readouterr()


def test_bad_plant_specs_are_one_line_errors_with_exit_2(tmp_path, capsys):
    for k, (spec, match) in enumerate(_bad_specs(tmp_path)):
        path = tmp_path / f"bad{k}.plant.json"
        path.write_text(json.dumps({"format": "tsfuzzy-plant/1", **spec}))
        out = tmp_path / f"out{k}"
        code, cap = _run_script("rollout", [str(path), "--baseline", "zero", "--t-final", "0.01", "--out", str(out)],
                                capsys)
        lines = cap.err.strip().splitlines()
        assert code == 2 and len(lines) == 1 and lines[0].startswith("error:") and match in lines[0], (match, cap.err)
        assert not out.exists()
    code, cap = _run_script("rollout", [str(tmp_path / "nowhere.plant.json"), "--baseline", "zero"], capsys)
    assert code == 2 and "the file does not exist" in cap.err and len(cap.err.strip().splitlines()) == 1


def test_the_residual_of_a_non_equilibrium_is_the_pendulums_acceleration(tmp_path):
    """The message's residual is x2' = (m g l sin x1) / J at x1 = 0.3 (closed form)."""
    from tsfuzzy.models.plants.mjcf_spec import MjcfPlant, PlantSpec

    (tmp_path / "pend.xml").write_text(PENDULUM)
    J = 2 * 0.5 ** 2 + 0.01
    want = 2 * 9.81 * 0.5 * math.sin(0.3) / J
    with pytest.raises(ValueError, match=rf"residual max \|x'\| = {want:.3g} \(at d/dt v:hinge"):
        MjcfPlant(PlantSpec(str(tmp_path / "pend.xml"), ("q:hinge", "v:hinge"), ("tau",),
                            operating_point={"x": [0.3, 0.0], "u": [0.0]}))
    p = MjcfPlant(PlantSpec(str(tmp_path / "pend.xml"), ("q:hinge", "v:hinge"), ("tau",)))
    np.testing.assert_allclose(p.dynamics([0.3, 0.1], [1.0]), [0.1, want + 2.0 / J], rtol=1e-9)
    np.testing.assert_array_equal(p.input_map, [[2.0]])


def test_render_frames_of_an_mjcf_plant(tmp_path):
    env = envs.make_env("TSFuzzy/MJCF-v0", plant=cartpole_spec(tmp_path), render_mode="rgb_array", width=64,
                        height=48)
    env.reset(seed=0)
    f = env.render()
    assert f.shape == (48, 64, 3) and f.dtype == np.uint8 and f.std() > 0
    env.close()
