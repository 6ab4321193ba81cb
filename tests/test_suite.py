"""The dm_control suite: dm_env conformance, discounts, shimmy, one implementation, render."""

import unittest

import dm_env
import numpy as np
import pytest
from dm_env import test_utils
from shimmy import DmControlCompatibilityV0

from smass_mj import suite
from smass_mj.envs import ShipEnv
from smass_mj.errors import SmassError

STRAIGHT = 2  # rudder 0 deg: straight ahead from env1's start runs into a cylinder
TINY_SCENARIO = """
name = "tiny"
time_limit = {time_limit}

[arena]
x = [-10.0, 10.0]
y = [-10.0, 10.0]

[start]
position = [0.0, 0.0]
heading_deg = 0.0

[[targets]]
position = [{target_x}, 0.0]
"""


def tiny(tmp_path, time_limit=2.0, target_x=8.0):
    path = tmp_path / f"tiny-{time_limit}-{target_x}.toml"
    path.write_text(TINY_SCENARIO.format(time_limit=time_limit, target_x=target_x))
    return path


def run_until_last(env, action):
    env.reset()
    for n in range(1, 2000):
        step = env.step(action)
        if step.last():
            return step, n
    raise AssertionError("no LAST step")


class NavigateConformance(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self):
        return suite.load("env1", "navigate", task_kwargs={"random": 0})

    def make_action_sequence(self):
        for _ in range(60):  # collides after about 42 decisions
            yield np.int64(STRAIGHT)


class ColregsConformance(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self):
        return suite.load("imazu01", "colregs", task_kwargs={"random": 0})

    def make_action_sequence(self):
        for _ in range(70):  # meets the head-on target ship after about 59 decisions
            yield np.int64(STRAIGHT)


class FlatObservationConformance(test_utils.EnvironmentTestMixin, unittest.TestCase):
    """``flat_observation=True``: the spec is the one flat array the observations are."""

    def make_object_under_test(self):
        return suite.load("env1", "navigate", task_kwargs={"random": 0},
                          environment_kwargs={"flat_observation": True})

    def make_action_sequence(self):
        for _ in range(60):
            yield np.int64(STRAIGHT)

    def test_the_flat_spec_is_the_gymnasium_observation(self):
        from smass_mj.envs import ShipEnv

        spec = self.make_object_under_test().observation_spec()
        space = ShipEnv("env1").observation_space
        assert list(spec) == ["observations"] and spec["observations"].shape == space.shape
        np.testing.assert_array_equal(spec["observations"].minimum, space.low)
        np.testing.assert_array_equal(spec["observations"].maximum, space.high)


def test_all_tasks_and_registry():
    assert set(suite.TASKS) == {"navigate", "colregs"}
    assert ("env1", "navigate") in suite.ALL_TASKS
    assert ("imazu22", "colregs") in suite.ALL_TASKS
    assert {s for s, _ in suite.tagged("imazu")} == {f"imazu{i:02d}" for i in range(1, 23)}
    assert all(t == "colregs" for _, t in suite.tagged("imazu"))
    with pytest.raises(ValueError, match="unknown task"):
        suite.load("env1", "dance")
    with pytest.raises(ValueError, match="n_sub_steps"):
        suite.load("env1", environment_kwargs={"n_sub_steps": 2})
    with pytest.raises(ValueError, match="target_ship_obs"):
        suite.load("imazu01", "colregs", task_kwargs={"target_ship_obs": 0})


def test_specs_discrete_and_continuous():
    env = suite.load("imazu05", "colregs", task_kwargs={"random": 0})
    spec = env.action_spec()
    assert isinstance(spec, dm_env.specs.DiscreteArray) and spec.num_values == 5
    obs_spec = env.observation_spec()
    assert list(obs_spec) == ["ranges", "rudder", "yaw_rate", "target", "target_ships"]
    assert obs_spec["target_ships"].shape == (33,)
    cont = suite.load("env2", task_kwargs={"action": "continuous", "observation": "paper"})
    spec = cont.action_spec()
    assert type(spec) is dm_env.specs.BoundedArray and spec.shape == (1,)
    assert spec.minimum == -1 and spec.maximum == 1
    assert list(cont.observation_spec()) == ["position", "rudder", "ranges"]
    step = cont.reset()
    step = cont.step(np.array([0.5], dtype=np.float32))
    assert step.mid() and cont.physics.rudder_command() == pytest.approx(np.radians(22.5))


def test_collision_ends_with_discount_zero():
    env = suite.load("env1", task_kwargs={"random": 0})
    step, n = run_until_last(env, STRAIGHT)
    assert env.physics.engine.state.episode.collision[0] and step.discount == 0.0 and n < 60
    assert env.step(STRAIGHT).first()


def test_time_limit_ends_with_discount_one(tmp_path):
    env = suite.load(tiny(tmp_path, time_limit=2.0), task_kwargs={"start_jitter": (0, 0)})
    step, n = run_until_last(env, STRAIGHT)
    assert step.discount == 1.0 and n == 10  # 2 s of 0.2 s decisions
    assert env.physics.time() == pytest.approx(2.0)
    assert not env.physics.terminated and env.physics.truncated


def test_success_ends_with_discount_zero(tmp_path):
    env = suite.load(tiny(tmp_path, time_limit=20.0, target_x=1.5),
                     task_kwargs={"start_jitter": (0, 0)})
    step, _ = run_until_last(env, STRAIGHT)
    assert env.physics.engine.state.episode.success[0] and step.discount == 0.0
    assert step.reward == pytest.approx(float(sum(
        env.physics.engine.state.episode.terms[0])))


def test_same_trajectory_as_the_gymnasium_env():
    """One implementation: the suite replays ShipEnv exactly for the same seeds/actions."""
    env = suite.load("env3", task_kwargs={"random": 7})
    rs = np.random.RandomState(7)
    engine_seed, episode_seed = (int(rs.randint(2**31 - 1)) for _ in range(2))
    gym_env = ShipEnv("env3", seed=engine_seed)
    obs, _ = gym_env.reset(seed=episode_seed)
    step = env.reset()
    np.testing.assert_array_equal(np.concatenate(list(step.observation.values())), obs)
    actions = np.random.default_rng(0).integers(0, 5, 200)
    for a in actions:
        obs, reward, terminated, truncated, info = gym_env.step(a)
        step = env.step(a)
        np.testing.assert_array_equal(np.concatenate(list(step.observation.values())), obs)
        assert step.reward == reward
        np.testing.assert_array_equal(env.physics.position(), info["position"])
        assert env.physics.rudder() == info["rudder"]
        if terminated or truncated:
            assert step.last() and step.discount == (0.0 if terminated else 1.0)
            break
        assert step.mid()


def test_named_accessors_follow_the_conventions(tmp_path):
    env = suite.load(tiny(tmp_path, time_limit=20.0), task_kwargs={"start_jitter": (0, 0)})
    env.reset()
    p = env.physics
    assert p.position() == pytest.approx([0.0, 0.0]) and p.heading() == 0.0
    assert p.target_vector() == pytest.approx([8.0, 0.0], abs=1e-9)
    assert p.velocity() == pytest.approx([p.engine.ship.speed, 0.0])
    assert p.ranges().shape == (24,) and p.timestep() == pytest.approx(0.2)
    for _ in range(5):
        env.step(4)  # +45 deg: starboard, turns clockwise
    assert p.rudder_command() == pytest.approx(np.radians(45.0))
    assert 0 < p.rudder() <= p.rudder_command()
    assert p.yaw_rate() < 0 and p.heading() < 0
    ahead, port = p.target_vector()
    assert port > 0  # the target at (8, 0) is now on the port side


def test_shimmy_turns_it_into_a_stepping_gymnasium_env():
    gym_env = DmControlCompatibilityV0(suite.load("imazu05", "colregs"))
    obs, _ = gym_env.reset(seed=3)
    again, _ = gym_env.reset(seed=3)
    for key in obs:
        np.testing.assert_array_equal(obs[key], again[key])  # seeds reach the engine
    assert gym_env.observation_space.contains(obs)
    gym_env.action_space.seed(0)
    for _ in range(400):  # imazu05 has a 60 s (300 decision) time limit
        obs, reward, terminated, truncated, _ = gym_env.step(gym_env.action_space.sample())
        assert gym_env.observation_space.contains(obs) and isinstance(reward, float)
        if terminated or truncated:
            break
    else:
        raise AssertionError("no episode end")
    gym_env.close()


def test_render_headless():
    env = suite.load("env3")
    env.reset()
    try:
        img = env.physics.render(120, 160)
    except SmassError as e:
        pytest.skip(f"no headless OpenGL here: {e}")
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.std() > 5  # not a blank frame
    top = env.physics.render(120, 160, camera_id="top")
    assert not np.array_equal(img, top)
    env.physics.free()
