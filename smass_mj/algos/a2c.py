"""Synchronous advantage actor-critic (A2C): the paper's "AC" baseline (Section 5.3).

Read top to bottom: :class:`Config` (defaults = ``train/a2c.toml``), :class:`Agent` (the
same separate actor and critic as PPO, 2 x 128 ReLU each) and the :class:`Trainer`, whose
``iterate()`` collects a short rollout of ``num_steps`` steps in every sub-environment,
computes n-step returns ``G_t = r_t + gamma * G_{t+1}`` bootstrapped from the critic, and
takes exactly one gradient step on ``-log pi(a|s) * (G - V(s))`` and ``(G - V(s))^2``.

Episode ends follow the SAME_STEP autoreset contract: a terminated step gets no bootstrap,
a truncated step is bootstrapped from V(final_obs).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn
from torch.distributions import Categorical

from smass_mj.algos.common import (
    ObsNormalizer,
    RolloutStats,
    discounted_returns,
    explained_variance,
    final_observations,
    load_optimizer,
    mlp,
)
from smass_mj.errors import ConfigError

NAME = "a2c"
ACTION = "discrete"  # the env's action option this algorithm needs


@dataclass
class Config:
    """A2C hyperparameters; the defaults equal ``train/a2c.toml``."""

    num_envs: int = 16  # parallel sub-environments
    num_steps: int = 5  # n of the n-step return; one gradient step per num_envs * num_steps
    learning_rate: float = 7e-4  # RMSprop, actor and critic
    rmsprop_alpha: float = 0.99
    gamma: float = 0.95  # discount (Table 1)
    ent_coef: float = 0.01  # entropy bonus
    max_grad_norm: float = 0.5  # per network
    norm_adv: bool = False  # normalise advantages over the rollout
    normalize_obs: bool = True  # running mean/std observation normalisation
    reward_scale: float = 1.0  # rewards are multiplied by this before learning
    hidden_size: int = 128  # width of the two hidden layers (Section 4.1)


class Agent(nn.Module):
    """Separate actor (logits over the 5 rudder actions) and critic (state value)."""

    def __init__(self, obs_dim: int, n_actions: int, hidden_size: int) -> None:
        super().__init__()
        hidden = (hidden_size, hidden_size)
        self.actor = mlp(obs_dim, n_actions, hidden, out_gain=0.01)
        self.critic = mlp(obs_dim, 1, hidden, out_gain=1.0)

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs).squeeze(-1)

    def policy(self, obs: torch.Tensor) -> Categorical:
        return Categorical(logits=self.actor(obs))


class Trainer:
    """Collects short rollouts and takes one actor and one critic step per ``iterate()``."""

    def __init__(self, config: Config, envs: gym.vector.VectorEnv, stats: RolloutStats) -> None:
        if not isinstance(envs.single_action_space, gym.spaces.Discrete):
            raise ConfigError(
                f"{NAME} needs a Discrete action space, got {envs.single_action_space}"
            )
        self.config = config
        self.envs = envs
        self.stats = stats
        self.obs_dim = int(envs.single_observation_space.shape[0])
        self.n_actions = int(envs.single_action_space.n)
        self.agent = Agent(self.obs_dim, self.n_actions, config.hidden_size)
        self.actor_optim = torch.optim.RMSprop(
            self.agent.actor.parameters(),
            config.learning_rate,
            alpha=config.rmsprop_alpha,
            eps=1e-5,
        )
        self.critic_optim = torch.optim.RMSprop(
            self.agent.critic.parameters(),
            config.learning_rate,
            alpha=config.rmsprop_alpha,
            eps=1e-5,
        )
        self.obs_norm = ObsNormalizer(self.obs_dim, enabled=config.normalize_obs)
        self.global_step = 0  # environment steps, summed over sub-environments
        self.updates = 0
        self.next_obs = np.zeros((config.num_envs, self.obs_dim), dtype=np.float32)  # raw

    def reset_envs(self, seed: int) -> None:
        """Start fresh episodes in every sub-environment (at the start and on resume)."""
        obs, _ = self.envs.reset(seed=seed)
        self.obs_norm.update(obs)
        self.next_obs = obs

    def iterate(self) -> dict[str, float]:
        """One rollout of ``num_steps`` vector steps, then one gradient step per network."""
        cfg = self.config
        shape = (cfg.num_steps, cfg.num_envs)
        obs_buf = torch.zeros(shape + (self.obs_dim,))
        actions = torch.zeros(shape, dtype=torch.long)
        rewards = torch.zeros(shape)
        terminated = torch.zeros(shape, dtype=torch.bool)
        truncated = torch.zeros(shape, dtype=torch.bool)
        final_values = torch.zeros(shape)

        # --- rollout ----------------------------------------------------------------------
        for t in range(cfg.num_steps):
            obs = torch.from_numpy(self.obs_norm.normalize(self.next_obs))
            with torch.no_grad():
                action = self.agent.policy(obs).sample()
            obs_buf[t], actions[t] = obs, action
            next_obs, reward, term, trunc, infos = self.envs.step(action.numpy())
            self.stats.record(infos)
            rewards[t] = torch.as_tensor(reward, dtype=torch.float32) * cfg.reward_scale
            terminated[t] = torch.as_tensor(term)
            truncated[t] = torch.as_tensor(trunc) & ~terminated[t]
            if truncated[t].any():
                final_obs, _ = final_observations(infos, next_obs)
                with torch.no_grad():
                    v_final = self.agent.value(torch.from_numpy(self.obs_norm.normalize(final_obs)))
                final_values[t] = torch.where(truncated[t], v_final, 0.0)
            self.obs_norm.update(next_obs)
            self.next_obs = next_obs
            self.global_step += cfg.num_envs
        with torch.no_grad():
            last_value = self.agent.value(torch.from_numpy(self.obs_norm.normalize(self.next_obs)))
        returns = discounted_returns(
            rewards, terminated, truncated, final_values, last_value, cfg.gamma
        )

        # --- one gradient step ------------------------------------------------------------
        b_obs, b_actions, b_returns = (
            obs_buf.reshape(-1, self.obs_dim),
            actions.reshape(-1),
            returns.reshape(-1),
        )
        dist = self.agent.policy(b_obs)
        values = self.agent.value(b_obs)
        advantages = (b_returns - values).detach()
        if cfg.norm_adv:
            advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        entropy = dist.entropy().mean()
        actor_loss = -(dist.log_prob(b_actions) * advantages).mean() - cfg.ent_coef * entropy
        critic_loss = 0.5 * ((values - b_returns) ** 2).mean()

        self.actor_optim.zero_grad()
        actor_loss.backward()
        nn.utils.clip_grad_norm_(self.agent.actor.parameters(), cfg.max_grad_norm)
        self.actor_optim.step()
        self.critic_optim.zero_grad()
        critic_loss.backward()
        nn.utils.clip_grad_norm_(self.agent.critic.parameters(), cfg.max_grad_norm)
        self.critic_optim.step()
        self.updates += 1
        return {
            "actor_loss": actor_loss.item(),
            "critic_loss": critic_loss.item(),
            "entropy": entropy.item(),
            "explained_variance": explained_variance(values.detach(), b_returns),
        }

    # --- checkpointing --------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        return {
            "agent": self.agent.state_dict(),
            "actor_optim": self.actor_optim.state_dict(),
            "critic_optim": self.critic_optim.state_dict(),
            "obs_norm": self.obs_norm.state_dict(),
            "global_step": self.global_step,
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.agent.load_state_dict(state["agent"])
        load_optimizer(self.actor_optim, state["actor_optim"])
        load_optimizer(self.critic_optim, state["critic_optim"])
        self.obs_norm.load_state_dict(state["obs_norm"])
        self.global_step = int(state["global_step"])
        self.updates = int(state["updates"])

    def policy_state(self) -> dict[str, Any]:
        """What an exported policy needs: actor weights, normaliser, architecture."""
        return {
            "weights": self.agent.actor.state_dict(),
            "obs_norm": self.obs_norm.state_dict(),
            "arch": {
                "head": "categorical",
                "hidden": [self.config.hidden_size] * 2,
                "obs_dim": self.obs_dim,
                "action_dim": self.n_actions,
            },
        }
