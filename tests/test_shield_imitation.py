"""PPO-GAE's ``shield_imitation``: the supervised term toward the safety filter's command on
the decisions the filter replaced (smass_mj/algos/ppo_gae.py), and the ``shield_choice``
info it learns from."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
import torch
from toy_vec_env import ToyVecEnv

from smass_mj.algos import ppo_gae
from smass_mj.algos.common import RolloutStats, seed_everything
from smass_mj.envs import make_vec
from smass_mj.errors import ConfigError
from smass_mj.training.config import load_config

FORBIDDEN = (0, 1)  # the toy filter replaces the two port turns ...
REPLACEMENT = 3  # ... by the small starboard turn


class FilteredToyVecEnv(ToyVecEnv):
    """The toy task behind a filter that replaces every port turn by ``REPLACEMENT`` and
    reports it as the smass-mj envs do (``shielded``, ``shield_choice``, also in the
    ended episodes' ``final_info``)."""

    def step(self, actions: np.ndarray) -> tuple[Any, ...]:
        actions = np.asarray(actions, dtype=np.int64)
        replaced = np.isin(actions, FORBIDDEN)
        applied = np.where(replaced, REPLACEMENT, actions)
        choice = np.where(replaced, REPLACEMENT, -1)
        obs, reward, term, trunc, infos = super().step(applied)
        infos["shielded"], infos["shield_choice"] = replaced, choice
        if "final_info" in infos:
            infos["final_info"]["shielded"] = replaced
            infos["final_info"]["shield_choice"] = choice
        return obs, reward, term, trunc, infos


def port_turn_probability(weight: float, updates: int = 12) -> float:
    """The trained actor's mean probability of the filtered port turns on fresh states."""
    seed_everything(0)
    cfg = ppo_gae.Config(num_envs=8, num_steps=32, update_epochs=4, num_minibatches=4,
                         shield_imitation=weight)
    trainer = ppo_gae.Trainer(cfg, FilteredToyVecEnv(8, seed=0), RolloutStats())
    trainer.reset_envs(0)
    logs = [trainer.iterate() for _ in range(updates)]
    if weight > 0:
        assert all(0.0 < log["shield_rate"] <= 1.0 for log in logs)
        assert all(log["imitation_loss"] > 0.0 for log in logs)
    else:
        assert "shield_rate" not in logs[0] and "imitation_loss" not in logs[0]
    obs = ToyVecEnv(256, seed=1).reset(seed=1)[0]
    with torch.no_grad():
        p = trainer.agent.log_policy(torch.from_numpy(trainer.obs_norm.normalize(obs))).exp()
    return float(p[:, list(FORBIDDEN)].sum(1).mean())


def test_imitation_moves_the_policy_off_the_commands_the_filter_replaces() -> None:
    # The filter takes the port turns away, so without the term nothing tells the policy
    # they are not what the ship does: their probability stays near its initial 2/5.
    plain = port_turn_probability(0.0)
    imitated = port_turn_probability(5.0)
    assert plain > 0.25
    assert imitated < 0.1 and imitated < 0.3 * plain


def test_filter_choices_of_ended_episodes_come_from_their_final_info() -> None:
    infos = {"shield_choice": np.array([-1, -1, 2, -1]),
             "final_info": {"shield_choice": np.array([0, 4, 0, -1])},
             "_final_info": np.array([False, True, False, True])}
    assert ppo_gae.filter_choices(infos).tolist() == [-1, 4, 2, -1]
    assert ppo_gae.filter_choices({"shield_choice": np.array([1, -1])}).tolist() == [1, -1]


def test_shield_choice_is_the_action_the_filter_applied() -> None:
    """In the vector env, ``shield_choice`` is -1 exactly where the filter kept the
    policy's action, and otherwise the action whose command the ship executes."""
    env = make_vec("env5", 4, shield=True)
    _, info = env.reset(seed=0)
    assert info["shield_choice"].tolist() == [-1] * 4
    table = env.unwrapped.engine.params.discrete_rudder
    replaced = 0
    for _ in range(150):  # amidships toward the obstacles: the filter steers away
        _, _, _, _, info = env.step(np.full(4, 2))
        choice = info["shield_choice"]
        assert ((choice >= 0) == info["shielded"]).all()
        live = choice >= 0
        np.testing.assert_array_equal(info["rudder_command"][live], table[choice[live]])
        replaced += int(live.sum())
    assert replaced > 0
    env.close()


def test_imitation_needs_the_filter_in_the_loop() -> None:
    with pytest.raises(ConfigError, match="needs env.shield = true"):
        load_config(algorithm="ppo-gae", overrides=["shield_imitation=1"])
    config = load_config(algorithm="ppo-gae", overrides=["shield_imitation=1", "env.shield=true"])
    assert config.algo.shield_imitation == 1.0
    with pytest.raises(ConfigError, match="shield_imitation"):
        load_config(algorithm="ppo-gae", overrides=["shield_imitation=-1"])
