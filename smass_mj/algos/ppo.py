"""PPO without GAE: the paper's "traditional PPO" baseline (Section 5.3).

Identical to :mod:`smass_mj.algos.ppo_gae` — the same networks, rollout, clipped
surrogate, normalisation and gradient clipping, read them there — except for the
advantage: the discounted Monte-Carlo return of each step (bootstrapped from the critic
where the rollout or a truncated episode cuts the sum short) minus the value baseline,
``A_t = G_t - V(s_t)``, with no lambda-weighting (GAE with lambda = 1 is the same
estimator; a test checks it). The critic's targets are the returns G_t.

:class:`Config` defaults equal ``train/ppo.toml``: ppo-gae's without ``gae_lambda``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from smass_mj.algos import ppo_gae
from smass_mj.algos.common import discounted_returns

NAME = "ppo"
ACTION = "discrete"  # the env's action option this algorithm needs


@dataclass
class Config:
    """PPO hyperparameters; the defaults equal ``train/ppo.toml``."""

    num_envs: int = 16  # parallel sub-environments
    num_steps: int = 128  # steps per sub-environment per rollout (rollout = num_envs * num_steps)
    learning_rate: float = 3e-4  # Adam, actor and critic
    gamma: float = 0.95  # discount (Table 1)
    update_epochs: int = 10  # passes over each rollout
    num_minibatches: int = 8
    clip_coef: float = 0.2  # surrogate clipping epsilon (Table 1)
    ent_coef: float = 0.01  # entropy bonus
    max_grad_norm: float = 0.5  # per network
    norm_adv: bool = True  # normalise advantages per minibatch
    normalize_obs: bool = True  # running mean/std observation normalisation
    reward_scale: float = 1.0  # rewards are multiplied by this before learning
    hidden_size: int = 128  # width of the two hidden layers (Section 4.1)
    shield_imitation: float = 0.0  # pull toward the safety filter's replacements (ppo_gae)


Agent = ppo_gae.Agent


class Trainer(ppo_gae.Trainer):
    """PPO-GAE's trainer with Monte-Carlo advantages."""

    name = NAME

    def estimate_advantages(
        self,
        rewards: torch.Tensor,
        values: torch.Tensor,
        terminated: torch.Tensor,
        truncated: torch.Tensor,
        final_values: torch.Tensor,
        last_value: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """(G_t - V(s_t), G_t) of a (T, N) rollout."""
        returns = discounted_returns(
            rewards, terminated, truncated, final_values, last_value, self.config.gamma
        )
        return returns - values, returns
