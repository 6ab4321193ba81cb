"""PPO with generalised advantage estimation: the paper's "improved PPO" (Sections 3, 4.1).

Read top to bottom: the hyperparameters (:class:`Config`, defaults = ``train/ppo-gae.toml``;
gamma 0.95, lambda 0.99 and clip 0.2 from the paper's Table 1), the networks
(:class:`Agent`: separate actor and critic, two fully connected layers of 128 with ReLU
each; with camera observations each behind its own small CNN,
:mod:`smass_mj.algos.pixels`), the advantage estimator (:func:`compute_gae`) and the
:class:`Trainer`, whose ``iterate()`` collects one rollout and then runs the
clipped-surrogate update.

Trained with the safety filter in the loop (``env.shield``), ``shield_imitation`` adds a
supervised term on the decisions the filter replaced: the actor's cross-entropy against
the filter's command, ``-log pi(a_filter | s)``, summed over those decisions and divided
by the minibatch size (the filter as the expert of DAgger, Ross et al. 2011, whose
corrections come in the states the policy itself visits). The PPO surrogate still scores
the policy's own proposal, whose reward carries the filter's intervention cost.

Episode ends follow the SAME_STEP autoreset contract: a terminated step gets no bootstrap,
a truncated step is bootstrapped from V(final_obs).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from smass_mj.algos.common import (
    NumpyMLP,
    ObsNormalizer,
    RolloutStats,
    explained_variance,
    final_observations,
    load_optimizer,
    mlp,
)
from smass_mj.algos.pixels import (
    ObservationLayout,
    feature_dim,
    learn_statistics,
    network,
    normalized,
)
from smass_mj.errors import ConfigError

NAME = "ppo-gae"
ACTION = "discrete"  # the env's action option this algorithm needs


@dataclass
class Config:
    """PPO-GAE hyperparameters; the defaults equal ``train/ppo-gae.toml``."""

    num_envs: int = 16  # parallel sub-environments
    num_steps: int = 128  # steps per sub-environment per rollout (rollout = num_envs * num_steps)
    learning_rate: float = 3e-4  # Adam, actor and critic
    gamma: float = 0.95  # discount (Table 1)
    gae_lambda: float = 0.99  # GAE lambda (Table 1)
    update_epochs: int = 10  # passes over each rollout
    num_minibatches: int = 8
    clip_coef: float = 0.2  # surrogate clipping epsilon (Table 1)
    ent_coef: float = 0.01  # entropy bonus
    max_grad_norm: float = 0.5  # per network
    norm_adv: bool = True  # normalise advantages per minibatch
    normalize_obs: bool = True  # running mean/std observation normalisation
    reward_scale: float = 1.0  # rewards are multiplied by this before learning
    hidden_size: int = 128  # width of the two hidden layers (Section 4.1)
    # weight of the cross-entropy that pulls the actor toward the safety filter's command
    # on the decisions the filter replaced (needs env.shield; 0: off; see Trainer.iterate)
    shield_imitation: float = 0.0


class Agent(nn.Module):
    """Separate actor (logits over the 5 rudder actions) and critic (state value); with an
    image in the observations (``layout``), each reads it through its own encoder."""

    def __init__(self, obs_dim: int | ObservationLayout, n_actions: int, hidden_size: int
                 ) -> None:
        super().__init__()
        hidden = (hidden_size, hidden_size)
        layout = obs_dim if isinstance(obs_dim, ObservationLayout) else ObservationLayout(
            obs_dim)
        self.pixels = layout.image is not None
        n = feature_dim(layout)
        self.actor = mlp(n, n_actions, hidden, out_gain=0.01)
        self.critic = mlp(n, 1, hidden, out_gain=1.0)
        if self.pixels:
            self.actor, self.critic = network(layout, self.actor), network(layout,
                                                                           self.critic)

    def value(self, obs: torch.Tensor) -> torch.Tensor:
        return self.critic(obs).squeeze(-1)

    def log_policy(self, obs: torch.Tensor) -> torch.Tensor:
        """log pi(a|s) of every action, (B, n_actions): a categorical over the logits,
        written out (torch.distributions.Categorical costs more than the network here)."""
        return torch.log_softmax(self.actor(obs), dim=-1)



def sample_actions(logits: np.ndarray) -> np.ndarray:
    """One action per row drawn from the categorical softmax(logits) (B, n_actions), by
    inverse-CDF sampling (a fraction of torch.multinomial's cost on small batches); the
    uniforms come from torch's generator, so a run's random stream is torch's alone."""
    p = np.exp(logits - logits.max(axis=1, keepdims=True))  # unnormalised probabilities
    cdf = np.cumsum(p, axis=1)
    u = torch.rand(logits.shape[0], 1).numpy() * cdf[:, -1:]
    return np.minimum((cdf < u).sum(axis=1), logits.shape[1] - 1)


def update_diagnostics(losses: list[torch.Tensor], ratios: list[torch.Tensor],
                       clip_coef: float) -> dict[str, float]:
    """An update's losses and ratio statistics, averaged over every minibatch of every
    epoch (equal sizes, so the mean over all samples): the (actor, critic, entropy) rows
    of ``losses``, approx KL(old || new) = E[(r - 1) - log r] and the fraction of samples
    whose ratio r was clipped, from the per-minibatch log-ratios ``ratios``."""
    nan = float("nan")
    actor_l, critic_l, entropy_l = torch.stack(losses).mean(0).tolist() if losses else [nan] * 3
    approx_kl = clip_frac = nan
    if ratios:
        log_r = torch.cat(ratios)
        r = log_r.exp()
        approx_kl = ((r - 1) - log_r).mean().item()
        clip_frac = ((r - 1).abs() > clip_coef).float().mean().item()
    return {"actor_loss": actor_l, "critic_loss": critic_l, "entropy": entropy_l,
            "approx_kl": approx_kl, "clip_frac": clip_frac}


def filter_choices(infos: dict[str, Any]) -> np.ndarray:
    """(N,) the action the safety filter applied in place of the policy's at this step,
    -1 where it kept it; for the sub-envs whose episode ended, from the ended episode's
    last info (the top level holds the new episode's)."""
    choice = np.asarray(infos["shield_choice"], dtype=np.int64)
    ended = infos.get("_final_info")
    if ended is not None and np.any(ended):
        choice = np.where(ended, infos["final_info"]["shield_choice"], choice)
    return choice


def compute_gae(
    rewards: torch.Tensor,
    values: torch.Tensor,
    terminated: torch.Tensor,
    truncated: torch.Tensor,
    final_values: torch.Tensor,
    last_value: torch.Tensor,
    gamma: float,
    lam: float,
) -> tuple[torch.Tensor, torch.Tensor]:
    """Generalised advantage estimation over a (T, N) rollout; returns (advantages, returns).

    ``delta_t = r_t + gamma * V_next - V(s_t)`` where V_next is 0 if the episode terminated
    at step t, ``final_values[t]`` = V(final_obs) if it was truncated, ``values[t + 1]``
    otherwise (``last_value`` after the last step). ``A_t = delta_t + gamma * lam * A_{t+1}``,
    restarting where an episode ended. ``returns = advantages + values`` (critic targets).
    """
    # the recursion runs over numpy views of the tensors: the same arithmetic, and a
    # numpy operation on one step's (N,) row costs a fraction of a torch one
    r, v, final_v, last_v = rewards.numpy(), values.numpy(), final_values.numpy(), \
        last_value.numpy()
    term, trunc = terminated.numpy(), truncated.numpy()
    num_steps = r.shape[0]
    advantages = np.zeros_like(r)
    next_advantage = np.zeros_like(last_v)
    for t in reversed(range(num_steps)):
        next_value = v[t + 1] if t + 1 < num_steps else last_v
        next_value = np.where(trunc[t], final_v[t], next_value)
        next_value = next_value * (~term[t])
        delta = r[t] + gamma * next_value - v[t]
        episode_goes_on = ~(term[t] | trunc[t])
        next_advantage = delta + gamma * lam * (next_advantage * episode_goes_on)  # float32
        advantages[t] = next_advantage
    advantages_t = torch.from_numpy(advantages)
    return advantages_t, advantages_t + values


class Trainer:
    """Collects rollouts from a vector env and updates the agent, one ``iterate()`` each."""

    name = NAME

    def __init__(self, config: Config, envs: gym.vector.VectorEnv, stats: RolloutStats) -> None:
        if not isinstance(envs.single_action_space, gym.spaces.Discrete):
            raise ConfigError(
                f"{self.name} needs a Discrete action space, got {envs.single_action_space}"
            )
        batch_size = config.num_envs * config.num_steps
        if batch_size % config.num_minibatches:
            raise ConfigError(
                f"{self.name}: num_envs * num_steps = {batch_size} is not divisible by "
                f"num_minibatches = {config.num_minibatches}"
            )
        self.config = config
        self.envs = envs
        self.stats = stats
        self.layout = ObservationLayout.of(envs.single_observation_space)
        self.obs_dim = self.layout.dim  # flat float32 observations (algos.pixels)
        self.n_actions = int(envs.single_action_space.n)
        self.agent = Agent(self.layout, self.n_actions, config.hidden_size)
        # One Adam over both networks: Adam is per parameter, so this is two Adams with the
        # same settings, and one backward of actor_loss + critic_loss gives each network
        # exactly its own loss's gradient (the networks share nothing), in half the calls.
        # fused=True: Adam's update as one kernel over all tensors (the same arithmetic as
        # the for-loop and foreach versions, fewer and larger kernels).
        self.optim = torch.optim.Adam(
            self.agent.parameters(), config.learning_rate, eps=1e-5, fused=True
        )
        self.obs_norm = ObsNormalizer(self.layout.state_dim, enabled=config.normalize_obs)
        self.global_step = 0  # environment steps, summed over sub-environments
        self.updates = 0
        self.next_obs = np.zeros((config.num_envs, self.obs_dim), dtype=np.float32)  # raw

    def reset_envs(self, seed: int) -> None:
        """Start fresh episodes in every sub-environment (at the start and on resume)."""
        obs, _ = self.envs.reset(seed=seed)
        obs = self.layout.flatten(obs)
        learn_statistics(self.obs_norm, self.layout, obs)
        self.next_obs = obs

    def iterate(self) -> dict[str, float]:
        """One rollout of ``num_steps`` vector steps, then ``update_epochs`` of PPO updates."""
        cfg = self.config
        shape = (cfg.num_steps, cfg.num_envs)
        # collected as numpy, turned into tensors once after the rollout
        obs_np = np.zeros(shape + (self.obs_dim,), dtype=np.float32)  # normalised, as acted on
        final_obs_np = np.zeros(shape + (self.obs_dim,), dtype=np.float32)  # of truncations
        actions_np = np.zeros(shape, dtype=np.int64)
        rewards_np = np.zeros(shape, dtype=np.float32)
        terminated_np = np.zeros(shape, dtype=bool)
        truncated_np = np.zeros(shape, dtype=bool)
        imitate = cfg.shield_imitation > 0.0
        filter_np = np.full(shape, -1, dtype=np.int64)  # the filter's action, -1: kept

        # --- rollout -------------------------------------------------------------------
        # The actor acts through a numpy copy of its weights (NumpyMLP): on a rollout's
        # num_envs observations torch's per-call overhead is most of a forward pass. The
        # networks do not change during the rollout, so the values of its states (and of
        # truncated episodes' final states) and the log-probabilities of the actions taken
        # are computed by torch after it, in one pass each.
        act = self.acting_policy()
        for t in range(cfg.num_steps):
            obs = normalized(self.obs_norm, self.layout, self.next_obs)
            action = sample_actions(act(obs))
            obs_np[t], actions_np[t] = obs, action
            next_obs, reward, term, trunc, infos = self.envs.step(action)
            next_obs = self.layout.flatten(next_obs)
            self.stats.record(infos)
            if imitate:
                filter_np[t] = filter_choices(infos)
            rewards_np[t] = reward
            terminated_np[t] = term
            truncated_np[t] = trunc & ~terminated_np[t]
            if truncated_np[t].any():
                final_obs_np[t] = normalized(self.obs_norm, self.layout,
                                             self.final_observations(infos, next_obs))
            learn_statistics(self.obs_norm, self.layout, next_obs)
            self.next_obs = next_obs
            self.global_step += cfg.num_envs
        obs_buf, actions = torch.from_numpy(obs_np), torch.from_numpy(actions_np)
        with torch.no_grad():
            last_value = self.agent.value(torch.from_numpy(
                normalized(self.obs_norm, self.layout, self.next_obs)))
            values = self.agent.value(obs_buf.view(-1, self.obs_dim)).view(shape)
            final_values = self.agent.value(torch.from_numpy(final_obs_np).view(-1, self.obs_dim))
            final_values = final_values.view(shape)
            log_p = self.agent.log_policy(obs_buf.view(-1, self.obs_dim))
            logprobs = log_p.gather(-1, actions.view(-1, 1)).view(shape)
        rewards = torch.from_numpy(rewards_np) * cfg.reward_scale
        terminated, truncated = torch.from_numpy(terminated_np), torch.from_numpy(truncated_np)
        final_values = torch.where(truncated, final_values, 0.0)
        advantages, returns = self.estimate_advantages(
            rewards, values, terminated, truncated, final_values, last_value
        )

        # --- update -----------------------------------------------------------------------
        b_obs = obs_buf.reshape(-1, self.obs_dim)
        b_actions, b_logprobs = actions.reshape(-1), logprobs.reshape(-1)
        b_advantages, b_returns = advantages.reshape(-1), returns.reshape(-1)
        b_values = values.reshape(-1)
        b_filter = torch.from_numpy(filter_np).reshape(-1)
        batch_size = b_obs.shape[0]
        minibatch_size = batch_size // cfg.num_minibatches
        actor_params = list(self.agent.actor.parameters())
        critic_params = list(self.agent.critic.parameters())
        losses: list[torch.Tensor] = []  # per minibatch (actor, critic, entropy), read at the end
        ratios: list[torch.Tensor] = []  # per minibatch log pi_new/pi_old, for KL and clipping
        imitation_l: list[torch.Tensor] = []  # per minibatch imitation loss
        for _epoch in range(cfg.update_epochs):
            # shuffle the rollout once, then take consecutive minibatches of the shuffled copy
            order = torch.randperm(batch_size)
            e_obs, e_actions, e_logprobs = b_obs[order], b_actions[order], b_logprobs[order]
            e_advantages, e_returns = b_advantages[order], b_returns[order]
            e_filter = b_filter[order] if imitate else b_filter
            if cfg.norm_adv:  # normalised per minibatch: each row below is one minibatch
                rows = e_advantages.view(cfg.num_minibatches, minibatch_size)
                rows = (rows - rows.mean(1, keepdim=True)) / (rows.std(1, keepdim=True) + 1e-8)
                e_advantages = rows.view(-1)
            for start in range(0, batch_size, minibatch_size):
                mb = slice(start, start + minibatch_size)
                log_p = self.agent.log_policy(e_obs[mb])
                new_logprob = log_p.gather(-1, e_actions[mb, None]).squeeze(-1)
                entropy = -(log_p.exp() * log_p).sum(-1).mean()
                log_ratio = new_logprob - e_logprobs[mb]
                ratio = log_ratio.exp()
                adv = e_advantages[mb]
                surrogate = torch.min(
                    ratio * adv, torch.clamp(ratio, 1 - cfg.clip_coef, 1 + cfg.clip_coef) * adv
                )
                actor_loss = -surrogate.mean() - cfg.ent_coef * entropy
                if imitate:  # -log pi(filter's action) where the filter replaced the policy's
                    target = e_filter[mb]
                    replaced = target >= 0
                    log_expert = log_p.gather(-1, target.clamp(min=0)[:, None]).squeeze(-1)
                    imitation = -(log_expert * replaced).sum() / minibatch_size
                    actor_loss = actor_loss + cfg.shield_imitation * imitation
                    imitation_l.append(imitation.detach())
                # 0.5 * mean((V - G)^2), as one operation (the same arithmetic)
                critic_loss = 0.5 * F.mse_loss(self.agent.value(e_obs[mb]), e_returns[mb])

                self.optim.zero_grad()
                (actor_loss + critic_loss).backward()
                for params in (actor_params, critic_params):  # each network's norm on its own
                    norm = nn.utils.get_total_norm([p.grad for p in params], foreach=True)
                    # clip_grad_norm_'s coefficient; at >= 1 its clipping multiplies by 1
                    if cfg.max_grad_norm / (norm + 1e-6) < 1.0:
                        nn.utils.clip_grads_with_norm_(params, cfg.max_grad_norm, norm,
                                                       foreach=True)
                self.optim.step()

                with torch.no_grad():
                    losses.append(torch.stack([actor_loss, critic_loss, entropy]))
                    ratios.append(log_ratio.detach())
        self.updates += 1
        log = update_diagnostics(losses, ratios, cfg.clip_coef)
        log["explained_variance"] = explained_variance(b_values, b_returns)
        if imitate:
            log |= {"shield_rate": float((filter_np >= 0).mean()),
                    "imitation_loss": torch.stack(imitation_l).mean().item()}
        return log

    def acting_policy(self) -> Any:
        """The actor's logits as a function of normalised flat observations (B, obs_dim),
        for the rollout: a numpy copy of an MLP actor (NumpyMLP), torch with an image."""
        if not self.agent.pixels:
            return NumpyMLP(self.agent.actor)

        def logits(obs: np.ndarray) -> np.ndarray:
            with torch.no_grad():
                return self.agent.actor(torch.from_numpy(obs)).numpy()
        return logits

    def final_observations(self, infos: dict[str, Any], next_obs: np.ndarray) -> np.ndarray:
        """The flat last observations of the episodes that ended this step (zeros
        elsewhere), from the SAME_STEP infos."""
        if not self.agent.pixels:
            return final_observations(infos, next_obs)[0]
        final = np.zeros_like(next_obs)
        mask = np.asarray(infos.get("_final_obs", np.zeros(len(next_obs), bool)), bool)
        if mask.any():
            final[mask] = self.layout.flatten(infos["final_obs"])[mask]
        return final

    def estimate_advantages(
        self,
        rewards: torch.Tensor,
        values: torch.Tensor,
        terminated: torch.Tensor,
        truncated: torch.Tensor,
        final_values: torch.Tensor,
        last_value: torch.Tensor,
    ) -> tuple[torch.Tensor, torch.Tensor]:
        """(advantages, critic targets) of a (T, N) rollout: GAE(gamma, lambda)."""
        return compute_gae(
            rewards, values, terminated, truncated, final_values, last_value,
            gamma=self.config.gamma, lam=self.config.gae_lambda,
        )

    # --- checkpointing --------------------------------------------------------------------

    def state_dict(self) -> dict[str, Any]:
        return {
            "agent": self.agent.state_dict(),
            "optim": self.optim.state_dict(),
            "obs_norm": self.obs_norm.state_dict(),
            "global_step": self.global_step,
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.agent.load_state_dict(state["agent"])
        load_optimizer(self.optim, state["optim"])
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
            } | ({"encoder": "pixels", "state_dim": self.layout.state_dim,
                  "image": list(self.layout.image)} if self.layout.image else {}),
        }
