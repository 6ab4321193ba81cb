"""What the gymnasium and dm_control faces take, and the one-line errors for the rest."""

from __future__ import annotations

import re

import gymnasium as gym
import numpy as np
import pytest

import smass_mj  # noqa: F401 - registers smass_mj/Ship-v0
from smass_mj import suite
from smass_mj.envs import ShipEnv, make_vec
from smass_mj.errors import ScenarioError
from smass_mj.paths import SCENARIOS_DIR


def test_a_path_and_a_plus_mix_reach_every_face() -> None:
    path = SCENARIOS_DIR / "env3.toml"
    assert ShipEnv(path).reset(seed=0)[1]["scenario"] == "env3"
    assert gym.make("smass_mj/Ship-v0", scenario=path).reset(seed=0)[1]["scenario"] == "env3"
    venv = gym.make_vec("smass_mj/Ship-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        scenario="env1+env2")
    _, infos = venv.reset(seed=0)
    assert infos["scenario"].tolist() == ["env1", "env2"]  # the vector infos name them too
    venv.close()


@pytest.mark.parametrize(("make", "message"), [
    (lambda: ShipEnv(["env2", "env1"]), "a mix of 2 scenarios needs at least 2 envs"),
    (lambda: make_vec(["env1", "env2", "env3"], 2), "a mix of 3 scenarios needs at least 3"),
    (lambda: ShipEnv(3), "scenario must be a name, a file path, a scenario or a list"),
    (lambda: ShipEnv(None), "scenario must be a name, a file path, a scenario or a list"),
])
def test_a_scenario_the_face_cannot_run_is_refused(make, message: str) -> None:
    with pytest.raises(ScenarioError, match=message):
        make()


@pytest.mark.parametrize(("make", "message"), [
    (lambda: ShipEnv("env1", start_jitter=5), "start_jitter must be"),
    (lambda: ShipEnv("env1", start_jitter="ab"), "start_jitter must be"),
    (lambda: ShipEnv("env1", start_jitter=(True, False)), "start_jitter must be"),
    (lambda: ShipEnv("env1", start_jitter=(0.0, 1e9)), "start_jitter must be at most"),
    (lambda: ShipEnv("env1", start_jitter=(1e6, 0.0)), "start_jitter must be at most"),
    (lambda: make_vec("env1", 1.5), "num_envs must be an integer >= 1"),
    (lambda: make_vec("env1", True), "num_envs must be an integer >= 1"),
    (lambda: ShipEnv("env1", seed=1.5), "seed must be a non-negative integer"),
    (lambda: ShipEnv("env1", seed=-1), "seed must be a non-negative integer"),
    (lambda: make_vec("env1", 2).reset(seed=(1, 2)), "seed must be a non-negative integer"),
    (lambda: ShipEnv("random", layout_seed=-1), "layout_seed must be >= 0"),
    (lambda: ShipEnv("env1", timestep=float("inf")), "timestep a finite number"),
    (lambda: suite.load("env1", task_kwargs={"random": -1}), "random must be an integer seed"),
    (lambda: suite.load("imazu05", "colregs", task_kwargs={"target_ship_obs": "3"}),
     "target_ship_obs must be an integer >= 1"),
])
def test_bad_option_values_are_one_line_errors(make, message: str) -> None:
    with pytest.raises(ValueError, match=message) as err:
        make()
    assert "\n" not in str(err.value)


def test_layout_seed_picks_the_pools_layouts() -> None:
    def start(seed: int) -> list[float]:
        return ShipEnv("random", layout_seed=seed, start_jitter=(0, 0)).reset(seed=0)[1][
            "position"]

    assert start(1) == start(1) and start(1) != start(2)


@pytest.mark.parametrize(("action", "kind"), [
    (np.array([2]), "discrete"), ("0.5", "continuous"), (True, "continuous"),
    (0.5, "continuous"), (np.array([[0.5]]), "continuous")])
def test_an_action_of_the_wrong_shape_or_type_is_refused(action, kind: str) -> None:
    env = ShipEnv("env1", action=kind)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="expected a (discrete|continuous) action .*of shape"):
        env.step(action)
    env.step(np.array([0.5], dtype=np.float32) if kind == "continuous" else 2)  # still fine


def test_bool_and_string_continuous_actions_are_refused_by_the_vector_env() -> None:
    venv = make_vec("env1", 2, action="continuous")
    venv.reset(seed=0)
    for bad in (np.array([[True], [False]]), np.array([["0.5"], ["0.1"]])):
        with pytest.raises(ValueError, match="continuous actions must be numbers"):
            venv.step(bad)


def test_stepping_an_ended_episode_raises_until_reset() -> None:
    env = ShipEnv("env1", start_jitter=(0, 0))
    env.reset(seed=0)
    while True:
        *_, term, trunc, _ = env.step(0)  # hard to port: into the wall
        if term or trunc:
            break
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(0)
    env.reset(seed=1)
    env.step(2)


def test_huge_and_misshapen_actions_are_named_as_given() -> None:
    """An action far out of range is reported as it was given (no cast that wraps it or
    warns), and a dm_env action of the wrong shape by its own shape."""
    import warnings

    env = ShipEnv("env1")
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for action, shown in ((1e19, "1e+19"), (np.uint64(2**63 + 2), "9223372036854775810")):
            with pytest.raises(ValueError, match=f"in 0..4, got \\[{re.escape(shown)}\\]"):
                env.step(action)
    dm = suite.load("env1")
    dm.reset()
    with pytest.raises(ValueError, match=r"of shape \(\), got shape \(1,\)"):
        dm.step(np.array([2]))
