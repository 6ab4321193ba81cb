"""Deep deterministic policy gradient (DDPG): the paper's DDPG baseline (Section 5.3).

DDPG needs a continuous action, so it drives the env with ``action="continuous"``: one
rudder command in [-1, 1] (scaled by the env to the rudder limit) instead of the five
discrete rudder angles.

Read top to bottom: :class:`Config` (defaults = ``train/ddpg.toml``), the deterministic
:class:`Actor` (2 x 128 ReLU, tanh output) and the :class:`Critic` Q(s, a) (2 x 128 ReLU),
the :class:`ReplayBuffer`, and the :class:`Trainer`, whose ``iterate()`` steps every
sub-environment ``num_steps`` times with Gaussian exploration noise, stores the
transitions, then takes ``gradient_steps`` critic steps on the TD target
``r + gamma * (1 - terminated) * Q'(s', mu'(s'))`` (delayed actor steps every
``policy_frequency``) and Polyak-averages the target networks.

Episode ends follow the SAME_STEP autoreset contract: a truncated transition stores
``final_obs`` as its next state and is bootstrapped; a terminated one is not.

The replay buffer is not checkpointed (it can hold hundreds of MB): after a resume it
refills with the restored policy plus noise before gradient steps start again.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from torch import nn

from smass_mj.algos.common import (
    ObsNormalizer,
    RolloutStats,
    final_observations,
    load_optimizer,
    mlp,
)
from smass_mj.errors import ConfigError

NAME = "ddpg"
ACTION = "continuous"  # the env's action option this algorithm needs


@dataclass
class Config:
    """DDPG hyperparameters; the defaults equal ``train/ddpg.toml``."""

    num_envs: int = 4  # parallel sub-environments
    num_steps: int = 16  # vector steps per iterate()
    gradient_steps: int = 64  # critic steps per iterate() (64 = one per new transition)
    buffer_size: int = 200_000  # replay capacity, transitions
    batch_size: int = 256
    learning_starts: int = 5_000  # env steps of uniform random actions before learning
    actor_lr: float = 3e-4  # Adam
    critic_lr: float = 3e-4  # Adam
    gamma: float = 0.95  # discount (Table 1)
    tau: float = 0.005  # Polyak averaging of the target networks
    exploration_noise: float = 0.1  # Gaussian noise std, as a fraction of the action half-range
    policy_frequency: int = 2  # one actor (and target) update every this many critic steps
    normalize_obs: bool = True  # running mean/std observation normalisation
    reward_scale: float = 1.0  # rewards are multiplied by this before learning
    hidden_size: int = 128  # width of the two hidden layers (Section 4.1)


class Actor(nn.Module):
    """Deterministic policy mu(s) = bias + scale * tanh(net(s)), within the action bounds."""

    def __init__(
        self, obs_dim: int, action_dim: int, hidden_size: int, low: np.ndarray, high: np.ndarray
    ):
        super().__init__()
        self.net = mlp(obs_dim, action_dim, (hidden_size, hidden_size), out_gain=0.01)
        self.register_buffer("scale", torch.as_tensor((high - low) / 2.0, dtype=torch.float32))
        self.register_buffer("bias", torch.as_tensor((high + low) / 2.0, dtype=torch.float32))

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.bias + self.scale * torch.tanh(self.net(obs))


class Critic(nn.Module):
    """Action value Q(s, a) from the concatenated observation and action."""

    def __init__(self, obs_dim: int, action_dim: int, hidden_size: int) -> None:
        super().__init__()
        self.net = mlp(obs_dim + action_dim, 1, (hidden_size, hidden_size), out_gain=1.0)

    def forward(self, obs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.net(torch.cat([obs, action], dim=-1)).squeeze(-1)


class ReplayBuffer:
    """Ring buffer of raw transitions (observations are normalised when sampled)."""

    def __init__(self, capacity: int, obs_dim: int, action_dim: int) -> None:
        self.capacity = capacity
        self.obs = torch.zeros(capacity, obs_dim)
        self.next_obs = torch.zeros(capacity, obs_dim)
        self.actions = torch.zeros(capacity, action_dim)
        self.rewards = torch.zeros(capacity)
        self.terminated = torch.zeros(capacity, dtype=torch.bool)
        self.pos = 0
        self.size = 0

    def add(
        self,
        obs: np.ndarray,
        next_obs: np.ndarray,
        actions: torch.Tensor,
        rewards: torch.Tensor,
        terminated: torch.Tensor,
    ) -> None:
        """Append a batch of transitions (one per sub-environment)."""
        idx = (self.pos + torch.arange(obs.shape[0])) % self.capacity
        self.obs[idx] = torch.from_numpy(obs)
        self.next_obs[idx] = torch.from_numpy(next_obs)
        self.actions[idx] = actions
        self.rewards[idx] = rewards
        self.terminated[idx] = terminated
        self.pos = int(idx[-1] + 1) % self.capacity
        self.size = min(self.size + obs.shape[0], self.capacity)

    def sample(self, batch_size: int) -> tuple[torch.Tensor, ...]:
        idx = torch.randint(0, self.size, (batch_size,))
        return (
            self.obs[idx],
            self.next_obs[idx],
            self.actions[idx],
            self.rewards[idx],
            self.terminated[idx],
        )


class Trainer:
    """Steps the envs with exploration noise, learns from replay, one ``iterate()`` each."""

    def __init__(self, config: Config, envs: gym.vector.VectorEnv, stats: RolloutStats) -> None:
        space = envs.single_action_space
        if not isinstance(space, gym.spaces.Box):
            raise ConfigError(f"{NAME} needs a Box action space (action='continuous'), got {space}")
        self.config = config
        self.envs = envs
        self.stats = stats
        self.obs_dim = int(envs.single_observation_space.shape[0])
        self.action_dim = int(space.shape[0])
        self.low = torch.as_tensor(space.low, dtype=torch.float32)
        self.high = torch.as_tensor(space.high, dtype=torch.float32)
        self.actor = Actor(self.obs_dim, self.action_dim, config.hidden_size, space.low, space.high)
        self.critic = Critic(self.obs_dim, self.action_dim, config.hidden_size)
        self.actor_target = Actor(
            self.obs_dim, self.action_dim, config.hidden_size, space.low, space.high
        )
        self.critic_target = Critic(self.obs_dim, self.action_dim, config.hidden_size)
        self.actor_target.load_state_dict(self.actor.state_dict())
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.actor_optim = torch.optim.Adam(self.actor.parameters(), config.actor_lr)
        self.critic_optim = torch.optim.Adam(self.critic.parameters(), config.critic_lr)
        self.obs_norm = ObsNormalizer(self.obs_dim, enabled=config.normalize_obs)
        self.buffer = ReplayBuffer(config.buffer_size, self.obs_dim, self.action_dim)
        self.global_step = 0  # environment steps, summed over sub-environments
        self.updates = 0  # iterate() calls
        self.critic_steps = 0  # gradient steps, for the delayed actor update
        self.next_obs = np.zeros((config.num_envs, self.obs_dim), dtype=np.float32)  # raw

    def reset_envs(self, seed: int) -> None:
        """Start fresh episodes in every sub-environment (at the start and on resume)."""
        obs, _ = self.envs.reset(seed=seed)
        self.obs_norm.update(obs)
        self.next_obs = obs

    def _normalized(self, raw: torch.Tensor) -> torch.Tensor:
        return torch.from_numpy(self.obs_norm.normalize(raw.numpy()))

    def iterate(self) -> dict[str, float]:
        """``num_steps`` vector steps into the replay buffer, then ``gradient_steps`` updates."""
        cfg = self.config

        # --- interact ---------------------------------------------------------------------
        for _ in range(cfg.num_steps):
            if self.global_step < cfg.learning_starts:
                actions = self.low + (self.high - self.low) * torch.rand(
                    cfg.num_envs, self.action_dim
                )
            else:
                with torch.no_grad():
                    actions = self.actor(torch.from_numpy(self.obs_norm.normalize(self.next_obs)))
                noise = torch.randn_like(actions) * cfg.exploration_noise * self.actor.scale
                actions = torch.clamp(actions + noise, self.low, self.high)
            next_obs, reward, term, trunc, infos = self.envs.step(actions.numpy())
            self.stats.record(infos)
            final_obs, ended = final_observations(infos, next_obs)
            # the true next state of an ended episode is its final observation, not the reset one
            transition_next = np.where(ended[:, None], final_obs, next_obs)
            rewards = torch.as_tensor(reward, dtype=torch.float32) * cfg.reward_scale
            self.buffer.add(self.next_obs, transition_next, actions, rewards, torch.as_tensor(term))
            self.obs_norm.update(next_obs)
            self.next_obs = next_obs
            self.global_step += cfg.num_envs

        # --- learn ------------------------------------------------------------------------
        actor_losses, critic_losses, q_values = [], [], []
        # a resumed run (whose buffer is not checkpointed) also refills learning_starts
        # transitions first, as a fresh one has them when its step count gets there
        if self.global_step >= cfg.learning_starts and self.buffer.size >= max(
                cfg.batch_size, min(cfg.learning_starts, self.buffer.capacity)):
            for _ in range(cfg.gradient_steps):
                obs, next_obs, actions, rewards, terminated = self.buffer.sample(cfg.batch_size)
                obs, next_obs = self._normalized(obs), self._normalized(next_obs)
                with torch.no_grad():
                    next_q = self.critic_target(next_obs, self.actor_target(next_obs))
                    target = rewards + cfg.gamma * (~terminated) * next_q
                q = self.critic(obs, actions)
                critic_loss = ((q - target) ** 2).mean()
                self.critic_optim.zero_grad()
                critic_loss.backward()
                self.critic_optim.step()
                self.critic_steps += 1
                critic_losses.append(critic_loss.item())
                q_values.append(q.mean().item())

                if self.critic_steps % cfg.policy_frequency == 0:
                    actor_loss = -self.critic(obs, self.actor(obs)).mean()
                    self.actor_optim.zero_grad()
                    actor_loss.backward()
                    self.actor_optim.step()
                    actor_losses.append(actor_loss.item())
                    with torch.no_grad():
                        for net, target_net in (
                            (self.actor, self.actor_target),
                            (self.critic, self.critic_target),
                        ):
                            for p, p_target in zip(
                                net.parameters(), target_net.parameters(), strict=True
                            ):
                                p_target.lerp_(p, cfg.tau)
        self.updates += 1
        nan = float("nan")
        return {
            "actor_loss": float(np.mean(actor_losses)) if actor_losses else nan,
            "critic_loss": float(np.mean(critic_losses)) if critic_losses else nan,
            "q_mean": float(np.mean(q_values)) if q_values else nan,
        }

    # --- checkpointing --------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        return {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "actor_optim": self.actor_optim.state_dict(),
            "critic_optim": self.critic_optim.state_dict(),
            "obs_norm": self.obs_norm.state_dict(),
            "global_step": self.global_step,
            "updates": self.updates,
            "critic_steps": self.critic_steps,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.actor_target.load_state_dict(state["actor_target"])
        self.critic_target.load_state_dict(state["critic_target"])
        load_optimizer(self.actor_optim, state["actor_optim"])
        load_optimizer(self.critic_optim, state["critic_optim"])
        self.obs_norm.load_state_dict(state["obs_norm"])
        self.global_step = int(state["global_step"])
        self.updates = int(state["updates"])
        self.critic_steps = int(state["critic_steps"])

    def policy_state(self) -> dict[str, Any]:
        """What an exported policy needs: actor weights, normaliser, architecture."""
        return {
            "weights": self.actor.net.state_dict(),
            "obs_norm": self.obs_norm.state_dict(),
            "arch": {
                "head": "tanh",
                "hidden": [self.config.hidden_size] * 2,
                "obs_dim": self.obs_dim,
                "action_dim": self.action_dim,
                "action_low": self.low.tolist(),
                "action_high": self.high.tolist(),
            },
        }
