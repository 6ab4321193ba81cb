"""Algorithms, checkpoints, resume, policy files and configs, on the toy vector env."""

from __future__ import annotations

import dataclasses
import inspect
import json
import math
import os
import pickle
import signal
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from safetensors.torch import save_file
from toy_vec_env import ToyVecEnv, make_toy_vec

from smass_mj.algos import ALGORITHMS, get_algorithm, ppo_gae
from smass_mj.algos.common import ObsNormalizer, RolloutStats, discounted_returns, seed_everything
from smass_mj.errors import ConfigError, Interrupted, PolicyError
from smass_mj.paths import TRAIN_DIR
from smass_mj.training import (
    RunDir,
    export_policy,
    load_config,
    load_policy,
    resume,
    run_training,
)
from smass_mj.training import checkpoint as ckpt

torch.set_num_threads(1)

# small, fast PPO settings for the toy task: 256 env steps per update
FAST_PPO = ["num_envs=4", "num_steps=64", "update_epochs=4", "num_minibatches=4", "best_window=20"]


def train(
    tmp_path: Path,
    algo: str,
    steps: int,
    overrides: list[str],
    name: str = "run",
    make_env: Any = make_toy_vec,
    seed: int = 0,
) -> Path:
    return run_training(
        "toy", algo, steps, seed, tmp_path / name, None, overrides, None, True, None, make_env
    )


def steps_of(run: Path) -> list[int]:
    return [int(r["step"]) for r in RunDir(run).read_metrics()]


def one_line(exc: pytest.ExceptionInfo[BaseException]) -> str:
    message = str(exc.value)
    assert "\n" not in message and message
    return message


# --- advantage estimation ------------------------------------------------------------------

# A 4-step rollout of one env: step 1 terminates, step 2 is truncated with V(final_obs) = 10,
# the rollout ends after step 3 with V(next obs) = 3. gamma = lambda = 0.5.
R = torch.tensor([[1.0], [2.0], [3.0], [4.0]])
V = torch.tensor([[0.5], [1.0], [1.5], [2.0]])
TERM = torch.tensor([[False], [True], [False], [False]])
TRUNC = torch.tensor([[False], [False], [True], [False]])
FINAL_V = torch.tensor([[0.0], [0.0], [10.0], [0.0]])
LAST_V = torch.tensor([3.0])


def test_gae_hand_computed() -> None:
    # delta_3 = 4 + .5*3 - 2 = 3.5                      A_3 = 3.5
    # delta_2 = 3 + .5*10 - 1.5 = 6.5 (truncated)       A_2 = 6.5 (episode ended)
    # delta_1 = 2 + 0 - 1 = 1 (terminated)              A_1 = 1
    # delta_0 = 1 + .5*1 - .5 = 1                       A_0 = 1 + .25*1 = 1.25
    adv, ret = ppo_gae.compute_gae(R, V, TERM, TRUNC, FINAL_V, LAST_V, gamma=0.5, lam=0.5)
    assert adv.shape == ret.shape == (4, 1)
    assert torch.allclose(adv[:, 0], torch.tensor([1.25, 1.0, 6.5, 3.5]))
    assert torch.allclose(ret[:, 0], torch.tensor([1.75, 2.0, 8.0, 5.5]))


def test_discounted_returns_hand_computed() -> None:
    # G_3 = 4 + .5*3 = 5.5; G_2 = 3 + .5*10 = 8; G_1 = 2 (terminated); G_0 = 1 + .5*2 = 2
    ret = discounted_returns(R, TERM, TRUNC, FINAL_V, LAST_V, gamma=0.5)
    assert torch.allclose(ret[:, 0], torch.tensor([2.0, 2.0, 8.0, 5.5]))
    assert torch.allclose((ret - V)[:, 0], torch.tensor([1.5, 1.0, 6.5, 3.5]))  # ppo's advantages


def test_gae_shapes_and_lambda_one_is_monte_carlo() -> None:
    gen = torch.Generator().manual_seed(1)
    T, N = 7, 3
    rewards, values = torch.randn(T, N, generator=gen), torch.randn(T, N, generator=gen)
    term = torch.rand(T, N, generator=gen) < 0.2
    trunc = (torch.rand(T, N, generator=gen) < 0.2) & ~term
    final_v = torch.where(trunc, torch.randn(T, N, generator=gen), 0.0)
    last_v = torch.randn(N, generator=gen)
    adv, ret = ppo_gae.compute_gae(rewards, values, term, trunc, final_v, last_v, 0.9, 1.0)
    assert adv.shape == ret.shape == (T, N)
    mc = discounted_returns(rewards, term, trunc, final_v, last_v, 0.9)
    assert torch.allclose(ret, mc, atol=1e-5)
    assert torch.allclose(adv, mc - values, atol=1e-5)


# --- shared pieces -------------------------------------------------------------------------


def test_obs_normalizer_matches_numpy() -> None:
    rng = np.random.default_rng(0)
    data = rng.normal(3.0, 2.0, (500, 4))
    norm = ObsNormalizer(4)
    for chunk in np.split(data, 10):
        norm.update(chunk)
    assert np.allclose(norm.mean, data.mean(0), atol=1e-3)
    assert np.allclose(norm.var, data.var(0), atol=1e-2)
    assert abs(norm.normalize(data).mean()) < 0.01
    off = ObsNormalizer(4, enabled=False)
    off.update(data)
    assert np.array_equal(off.normalize(data[:3]), data[:3].astype(np.float32))


def test_rollout_stats_rates() -> None:
    stats = RolloutStats(window=3)
    infos = {
        "_final_info": np.array([True, True, False, True]),
        "final_info": {
            "is_success": np.array([True, False, False, False]),
            "collision": np.array([False, True, False, False]),
            "episode_return": np.array([3.0, -1.0, 0.0, 1.0]),
            "episode_length": np.array([10, 5, 0, 60]),
        },
    }
    stats.record(infos)
    assert stats.recent_score() == pytest.approx((1 / 3, 1.0))
    summary = stats.summary()
    assert (
        summary["success_rate"]
        == summary["collision_rate"]
        == summary["timeout_rate"]
        == pytest.approx(1 / 3)
    )
    assert math.isnan(stats.summary()["mean_return"])  # nothing new since
    assert stats.episodes == 3


# --- checkpoints ---------------------------------------------------------------------------


def small_trainer(seed: int) -> ppo_gae.Trainer:
    seed_everything(seed)
    cfg = ppo_gae.Config(num_envs=4, num_steps=32, update_epochs=2, num_minibatches=2)
    trainer = ppo_gae.Trainer(cfg, ToyVecEnv(4, seed=seed), RolloutStats())
    trainer.reset_envs(seed)
    return trainer


def test_checkpoint_round_trip(tmp_path: Path) -> None:
    a = small_trainer(0)
    a.iterate()
    path = tmp_path / "checkpoint.pt"
    ckpt.save_checkpoint(path, {"trainer": a.state_dict(), "rng": ckpt.capture_rng_state()})
    expected = [torch.rand(3), np.random.rand(3), __import__("random").random()]
    b = small_trainer(1)
    data = ckpt.load_checkpoint(path)
    b.load_state_dict(data["trainer"])
    for pa, pb in zip(a.agent.parameters(), b.agent.parameters(), strict=True):
        assert torch.equal(pa, pb)
    sa, sb = a.optim.state_dict()["state"], b.optim.state_dict()["state"]
    assert sa.keys() == sb.keys()
    assert all(torch.equal(sa[k]["exp_avg_sq"], sb[k]["exp_avg_sq"]) for k in sa)
    assert np.array_equal(a.obs_norm.mean, b.obs_norm.mean) and a.obs_norm.count == b.obs_norm.count
    assert (b.global_step, b.updates) == (a.global_step, a.updates) == (128, 1)
    ckpt.restore_rng_state(data["rng"])
    again = [torch.rand(3), np.random.rand(3), __import__("random").random()]
    assert torch.equal(expected[0], again[0]) and np.array_equal(expected[1], again[1])
    assert expected[2] == again[2]


def test_atomic_write_keeps_the_good_checkpoint(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "checkpoint.pt"
    ckpt.save_checkpoint(path, {"value": torch.tensor([1.0])})

    def killed_mid_write(obj: Any, f: Any) -> None:
        f.write(b"PK\x03\x04 half a zip")
        raise KeyboardInterrupt  # the process dies while writing

    monkeypatch.setattr(ckpt.torch, "save", killed_mid_write)
    with pytest.raises(KeyboardInterrupt):
        ckpt.save_checkpoint(path, {"value": torch.tensor([2.0])})
    monkeypatch.undo()
    assert torch.equal(ckpt.load_checkpoint(path)["value"], torch.tensor([1.0]))
    # a temp file left by a SIGKILL is never read in place of the real one
    (tmp_path / ".checkpoint.pt.999.tmp").write_bytes(b"garbage")
    assert torch.equal(ckpt.load_checkpoint(path)["value"], torch.tensor([1.0]))


MARKER = Path(os.environ.get("TMPDIR", "/tmp")) / "smass_mj_pickle_executed"


def _side_effect() -> None:
    MARKER.write_text("executed")


class Malicious:
    def __reduce__(self) -> tuple[Any, tuple[()]]:
        return (_side_effect, ())


@pytest.mark.filterwarnings("ignore:Detected pickle protocol")
def test_malicious_pickle_is_rejected_not_executed(tmp_path: Path) -> None:
    MARKER.unlink(missing_ok=True)
    zipped, legacy = tmp_path / "zip.pt", tmp_path / "legacy.pt"
    torch.save({"format": ckpt.FORMAT, "version": 1, "x": Malicious()}, zipped)
    legacy.write_bytes(pickle.dumps({"format": ckpt.FORMAT, "x": Malicious()}))
    for path in (zipped, legacy):
        with pytest.raises(PolicyError) as exc:
            ckpt.load_checkpoint(path)
        one_line(exc)
    assert not MARKER.exists()


def test_bad_checkpoints_raise_policy_error(tmp_path: Path) -> None:
    with pytest.raises(PolicyError, match="no such checkpoint") as exc:
        ckpt.load_checkpoint(tmp_path / "missing.pt")
    one_line(exc)
    corrupt = tmp_path / "corrupt.pt"
    corrupt.write_bytes(b"\x00\x01 not a checkpoint")
    with pytest.raises(PolicyError) as exc:
        ckpt.load_checkpoint(corrupt)
    one_line(exc)
    foreign = tmp_path / "foreign.pt"
    torch.save({"weights": torch.zeros(2)}, foreign)
    with pytest.raises(PolicyError, match="not a smass-mj checkpoint"):
        ckpt.load_checkpoint(foreign)


# --- training runs -------------------------------------------------------------------------


def toy_success_rate(policy: Any, episodes: int, seed: int) -> float:
    """Deterministic episodes of ``policy`` on the toy task; the fraction that succeed."""
    envs = make_toy_vec("toy", 8, seed)
    obs, _ = envs.reset(seed=seed)
    outcomes: list[bool] = []
    while len(outcomes) < episodes:
        obs, _, _, _, infos = envs.step(policy.act(obs))
        if "_final_info" in infos:
            outcomes += list(infos["final_info"]["is_success"][infos["_final_info"]])
    return float(np.mean(outcomes[:episodes]))


def test_ppo_gae_learns_the_toy_task(tmp_path: Path) -> None:
    run = train(tmp_path, "ppo-gae", 8192, FAST_PPO)
    first = RunDir(run).read_metrics()[:3]  # the first 768 steps: a nearly untrained policy
    new_episodes = np.diff([0] + [int(r["episodes"]) for r in first])
    success = np.array([float(r["success_rate"] or 0.0) for r in first])
    assert new_episodes.sum() >= 10
    assert (new_episodes * success).sum() / new_episodes.sum() < 0.3
    assert toy_success_rate(load_policy(run), episodes=40, seed=123) > 0.8
    layout = {p.name for p in run.iterdir()}
    assert {
        "config.toml",
        "metrics.csv",
        "checkpoint.pt",
        "best.pt",
        "policy.safetensors",
        "tb",
    } <= layout
    assert any(p.name.startswith("events.out.tfevents") for p in (run / "tb").iterdir())
    # every metrics row reached TensorBoard, at its step
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(run / "tb"))
    events.Reload()
    rows = RunDir(run).read_metrics()
    assert [e.step for e in events.Scalars("train/entropy")] == [int(r["step"]) for r in rows]
    assert [e.value for e in events.Scalars("train/episodes")] == [
        float(r["episodes"]) for r in rows]
    # best.pt is the state whose score checkpoint.pt records as the best
    best, last = ckpt.load_checkpoint(run / "best.pt"), ckpt.load_checkpoint(run / "checkpoint.pt")
    assert (best["loop"]["best_success"], best["loop"]["best_return"]) == (
        last["loop"]["best_success"], last["loop"]["best_return"])
    assert best["trainer"]["global_step"] <= last["trainer"]["global_step"]


def test_same_seed_same_run(tmp_path: Path) -> None:
    def rows(name: str) -> list[dict[str, str]]:
        run = train(tmp_path, "ppo-gae", 768, FAST_PPO, name=name, seed=5)
        timing = ("steps_per_s", "wall_time")
        return [{k: v for k, v in r.items() if k not in timing} for r in RunDir(run).read_metrics()]

    assert rows("a") == rows("b")


@pytest.mark.parametrize(
    "algo,overrides",
    [
        ("ppo", FAST_PPO),
        ("a2c", ["num_envs=4", "checkpoint_every=20"]),
        (
            "ddpg",
            ["learning_starts=256", "batch_size=64", "gradient_steps=8", "checkpoint_every=4"],
        ),
    ],
)
def test_baselines_run(tmp_path: Path, algo: str, overrides: list[str]) -> None:
    run = train(tmp_path, algo, 1024, overrides)
    rows = RunDir(run).read_metrics()
    assert steps_of(run)[-1] >= 1024
    assert all(r["critic_loss"] for r in rows[-2:])
    policy = load_policy(run / "policy.safetensors")
    obs = ToyVecEnv(3, seed=0).reset(seed=0)[0]
    actions = policy.act(obs)
    if algo == "ddpg":
        assert (
            actions.shape == (3, 1) and actions.dtype == np.float32 and np.all(np.abs(actions) <= 1)
        )
        assert policy.env_kwargs["action"] == "continuous"
    else:
        assert actions.shape == (3,) and set(actions.tolist()) <= set(range(5))


def test_an_episode_budget_stops_after_the_update_that_reaches_it(tmp_path: Path) -> None:
    calls: list[tuple[int, bool]] = []
    run = run_training("toy", "ppo-gae", 100_000, 0, tmp_path / "run", None,
                       [*FAST_PPO, "run.total_episodes=40", "checkpoint_every=2"], None, True,
                       None, make_toy_vec,
                       on_update=lambda row, r: calls.append((row["step"], row["checkpointed"])))
    episodes = [int(r["episodes"]) for r in RunDir(run).read_metrics()]
    assert episodes[-1] >= 40 > episodes[-2]
    assert calls == [(256 * k, k % 2 == 0) for k in range(1, len(episodes) + 1)]
    resume(run, make_toy_vec, overrides=["run.total_episodes=60"], quiet=True)  # train on
    episodes = [int(r["episodes"]) for r in RunDir(run).read_metrics()]
    assert episodes[-1] >= 60 > episodes[-2]


class CrashingEnv(ToyVecEnv):
    """Raises after ``crash_at`` vector steps: a training process that dies mid-update."""

    crash_at = 10**9

    def step(self, actions: np.ndarray) -> Any:
        if self.vector_steps >= self.crash_at:
            raise RuntimeError("simulated crash")
        return super().step(actions)


def test_resume_after_crash_continues_metrics(tmp_path: Path) -> None:
    def crashing(scenario: str, num_envs: int, seed: int | None = None, **kw: Any) -> ToyVecEnv:
        env = CrashingEnv(num_envs, seed=seed, **kw)
        env.crash_at = 64 * 10 + 5  # inside update 11; the last checkpoint is at update 9
        return env

    overrides = FAST_PPO + ["checkpoint_every=3"]
    with pytest.raises(RuntimeError, match="simulated crash"):
        train(tmp_path, "ppo-gae", 4096, overrides, make_env=crashing)
    run = tmp_path / "run"
    assert steps_of(run) == [256 * k for k in range(1, 11)]
    with open(run / "metrics.csv", "a") as f:
        f.write("27")  # a row cut short by the kill
    saved = ckpt.load_checkpoint(run / "checkpoint.pt")
    assert saved["trainer"]["updates"] == 9
    episodes_at_checkpoint = int(RunDir(run).read_metrics()[8]["episodes"])

    resume(run, make_toy_vec, quiet=True)
    rows = RunDir(run).read_metrics()
    steps = [int(r["step"]) for r in rows]
    assert steps == [256 * k for k in range(1, 17)]  # strictly increasing, no duplicates
    assert [int(r["update"]) for r in rows] == list(range(1, 17))
    episodes = [int(r["episodes"]) for r in rows]
    assert episodes == sorted(episodes) and episodes[9] >= episodes_at_checkpoint
    assert float(rows[9]["wall_time"]) > float(rows[8]["wall_time"])
    final = ckpt.load_checkpoint(run / "checkpoint.pt")
    assert final["trainer"]["global_step"] == 4096 and final["loop"]["env_resets"] == 2


def test_ctrl_c_saves_a_checkpoint_and_stops(tmp_path: Path) -> None:
    class InterruptedEnv(ToyVecEnv):
        def step(self, actions: np.ndarray) -> Any:
            if self.vector_steps == 64 * 2 + 10:  # during update 3
                signal.raise_signal(signal.SIGINT)
            return super().step(actions)

    def make(scenario: str, num_envs: int, seed: int | None = None, **kw: Any) -> ToyVecEnv:
        return InterruptedEnv(num_envs, seed=seed, **kw)

    before = signal.getsignal(signal.SIGINT)  # CI may start with SIGINT ignored
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(Interrupted, match="SIGINT at step 768") as stopped:
            train(tmp_path, "ppo-gae", 4096, FAST_PPO + ["checkpoint_every=100"],
                  make_env=make)
        assert stopped.value.signum == signal.SIGINT
        run = tmp_path / "run"
        assert steps_of(run) == [256, 512, 768]  # update 3 finished, then the loop stopped
        assert ckpt.load_checkpoint(run / "checkpoint.pt")["trainer"]["global_step"] == 768
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored
    finally:
        signal.signal(signal.SIGINT, before)
    run = run_training(None, None, 1024, 0, None, None, [], None, True, run, make_toy_vec)
    assert steps_of(run) == [256, 512, 768, 1024]


def test_resume_rejects_a_checkpoint_that_does_not_fit(tmp_path: Path) -> None:
    run = train(tmp_path, "ppo-gae", 256, FAST_PPO)
    with pytest.raises(PolicyError, match="observation size 7") as exc:
        resume(run, make_toy_vec, steps=512, overrides=["env.observation=paper"], quiet=True)
    one_line(exc)
    with pytest.raises(ConfigError, match="run uses 'ppo-gae'"):
        run_training("toy", "a2c", None, 0, None, None, [], None, True, run, make_toy_vec)
    with pytest.raises(ConfigError, match="already holds a run"):
        train(tmp_path, "ppo-gae", 256, FAST_PPO)
    (run / "checkpoint.pt").write_bytes(b"truncated")
    with pytest.raises(PolicyError, match="checkpoint.pt") as exc:
        resume(run, make_toy_vec, quiet=True)
    one_line(exc)


# --- policy files --------------------------------------------------------------------------


def test_policy_export_and_load(tmp_path: Path) -> None:
    run = train(tmp_path, "ppo-gae", 512, FAST_PPO)
    out = export_policy(run / "checkpoint.pt", tmp_path / "exported" / "p.safetensors")
    assert 10_000 < out.stat().st_size < 1_000_000
    from safetensors import safe_open

    with safe_open(str(out), "pt") as f:
        meta = json.loads(f.metadata()["smass_mj"])
    assert meta["algorithm"] == "ppo-gae" and meta["obs_dim"] == 7
    assert meta["action_space"] == {"type": "discrete", "n": 5}
    assert meta["env_kwargs"] == {
        "observation": "default",
        "reward": "default",
        "action": "discrete",
    }
    obs = ToyVecEnv(6, seed=4).reset(seed=4)[0]
    from_file, from_ckpt, from_dir = (
        load_policy(out),
        load_policy(run / "checkpoint.pt"),
        load_policy(run),
    )
    assert np.array_equal(from_file.act(obs), from_ckpt.act(obs))
    assert from_dir.act(obs).shape == (6,)
    single = from_file.act(obs[0])
    assert np.ndim(single) == 0 and int(single) == from_file.act(obs)[0]
    sampled = from_file.act(obs, deterministic=False)
    assert sampled.shape == (6,)
    with pytest.raises(PolicyError, match="observation size 7") as exc:
        from_file.act(np.zeros((2, 9), dtype=np.float32))
    one_line(exc)
    paper_env = ToyVecEnv(2, observation="paper")
    with pytest.raises(PolicyError, match="observation size 7"):
        from_file.check_env(paper_env.single_observation_space, paper_env.single_action_space)


def test_a_policy_trained_with_the_filter_runs_without_it(tmp_path: Path) -> None:
    """``env.shield`` is the training run's, not the policy's: the exported file does not
    carry it, and a file or checkpoint that does loads without it."""
    run = train(tmp_path, "ppo-gae", 512, FAST_PPO)
    saved = ckpt.load_checkpoint(run / "checkpoint.pt")
    saved["env_kwargs"]["shield"] = True  # as a run with env.shield = true stores it
    ckpt.save_checkpoint(run / "checkpoint.pt", saved)
    out = export_policy(run / "checkpoint.pt", tmp_path / "p.safetensors")
    from safetensors import safe_open

    with safe_open(str(out), "pt") as f:
        assert "shield" not in json.loads(f.metadata()["smass_mj"])["env_kwargs"]
    for source in (out, run / "checkpoint.pt"):
        assert "shield" not in load_policy(source).env_kwargs


def test_bad_policy_files(tmp_path: Path) -> None:
    garbage = tmp_path / "garbage.safetensors"
    garbage.write_bytes(b"garbage12345678")
    plain = tmp_path / "plain.safetensors"
    save_file({"w": torch.zeros(3)}, str(plain))
    wrong = tmp_path / "wrong.safetensors"
    meta = {
        "format": "smass-mj-policy",
        "version": 1,
        "algorithm": "ppo-gae",
        "obs_dim": 7,
        "action_space": {"type": "discrete", "n": 5},
        "arch": {"head": "categorical", "hidden": [128, 128], "obs_dim": 7, "action_dim": 5},
        "obs_norm": {"enabled": False, "clip": 10.0, "eps": 1e-8},
    }
    save_file(
        {
            "actor.0.weight": torch.zeros(128, 9),
            "obs_norm.mean": torch.zeros(7),
            "obs_norm.var": torch.ones(7),
        },
        str(wrong),
        metadata={"smass_mj": json.dumps(meta)},
    )
    for path in (garbage, plain, wrong, tmp_path / "missing.safetensors", tmp_path):
        with pytest.raises(PolicyError) as exc:
            load_policy(path)
        one_line(exc)


# --- configuration -------------------------------------------------------------------------


@pytest.mark.parametrize("name", list(ALGORITHMS))
def test_toml_defaults_equal_config_defaults(name: str) -> None:
    module = get_algorithm(name)
    data = tomllib.loads((TRAIN_DIR / f"{name}.toml").read_text())
    assert data["algorithm"] == name
    assert data["algo"] == dataclasses.asdict(module.Config())
    config = load_config(algorithm=name)
    assert config.algo == module.Config() and config.env_kwargs["action"] == module.ACTION


def test_paper_table1_config() -> None:
    config = load_config(TRAIN_DIR / "paper-table1.toml")
    assert config.algorithm == "ppo-gae"
    assert (config.algo.gamma, config.algo.gae_lambda, config.algo.clip_coef) == (0.95, 0.99, 0.2)
    assert config.algo.hidden_size == 128
    assert config.env == {"observation": "paper", "reward": "paper"}


def test_config_overrides_and_round_trip(tmp_path: Path) -> None:
    config = load_config(
        algorithm="ppo-gae",
        overrides=[
            "learning_rate=1e-3",
            "run.total_steps=1e4",
            "norm_adv=false",
            "env.reward=paper",
            "num_envs=2",
            "env.rudder_rate=inf",
            "start_jitter=0,2.5",
            "env.target_ship_obs=3",
            "env.shield=true",
        ],
    )
    assert config.algo.learning_rate == 1e-3 and config.run.total_steps == 10_000
    assert (
        config.algo.norm_adv is False
        and config.env["reward"] == "paper"
        and config.algo.num_envs == 2
    )
    assert config.env["rudder_rate"] == math.inf and config.env["start_jitter"] == [0.0, 2.5]
    assert config.env["target_ship_obs"] == 3 and config.env["shield"] is True
    path = tmp_path / "config.toml"
    path.write_text(config.to_toml())
    again = load_config(path)
    assert (
        again.algo == config.algo
        and again.run == config.run
        and again.env_kwargs == config.env_kwargs
    )


def test_reward_table_sets_weights_in_every_source(tmp_path: Path) -> None:
    """A config's [reward] (and reward.<name>= overrides) replaces those weights in every
    source of the mix, keeps the sources' other weights, and survives config.toml."""
    from smass_mj.scenarios import load
    from smass_mj.training.config import training_sources

    path = tmp_path / "c.toml"
    path.write_text('algorithm = "ppo-gae"\nscenario = "train-open+train-walls"\n'
                    '[reward]\nship_proximity = 4\ncolregs = 0.8\n')
    config = load_config(path, overrides=["reward.collision=-30", "ship_distance=2.0"])
    assert config.reward == {"ship_proximity": 4.0, "colregs": 0.8, "collision": -30.0,
                             "ship_distance": 2.0}
    own = load("train-open").reward
    sources = training_sources(config)
    assert [s.name for s in sources] == ["train-open", "train-walls"]
    for source in sources:
        r = source.reward
        assert (r.ship_proximity, r.colregs, r.collision, r.ship_distance) == (4, 0.8, -30, 2)
        assert (r.proximity, r.clearance) == (own.proximity, own.clearance)
    again = tmp_path / "config.toml"
    again.write_text(config.to_toml())
    assert load_config(again).reward == config.reward
    plain = load_config(algorithm="ppo-gae")
    plain.scenario = "train-open"
    assert plain.reward == {} and training_sources(plain) == "train-open"
    assert "[reward]" not in plain.to_toml()


@pytest.mark.parametrize(("text", "override", "match"), [
    ("[reward]\nship_proximty = 4.0\n", None, "unknown key reward.'ship_proximty'"),
    ("[reward]\ncolregs = \"high\"\n", None, "reward.colregs must be float"),
    ("[reward]\ncolregs = nan\n", None, "reward.colregs must be a finite number"),
    ("", "reward.colregs=lots", "reward.colregs must be float"),
    ("[reward]\nsafe_distance = 50.0\n", None, "reward.safe_distance"),
])
def test_bad_reward_tables(tmp_path: Path, text: str, override: str | None,
                           match: str) -> None:
    from smass_mj.training.config import training_sources

    path = tmp_path / "bad.toml"
    path.write_text(f'algorithm = "ppo-gae"\nscenario = "train-open"\n{text}')
    with pytest.raises(ConfigError, match=match) as exc:
        training_sources(load_config(path, overrides=[override] if override else []))
    assert one_line(exc)


def test_env_options_are_make_vec_options() -> None:
    envs = pytest.importorskip("smass_mj.envs")
    from smass_mj.envs.pixels import PIXEL_OBSERVATIONS, PIXEL_OPTIONS, split_options
    from smass_mj.training.config import ENV_OPTIONS

    camera = {"observation": "pixels", "pixel_size": 32, "pixel_camera": "own_chase"}
    assert set(split_options(camera)[0]) == {"observation"}  # what split_options takes
    assert set(PIXEL_OPTIONS) == set(camera) - {"observation"}
    assert set(ENV_OPTIONS) <= {*inspect.signature(envs.engine_options).parameters,
                                *PIXEL_OPTIONS}
    assert ENV_OPTIONS["observation"] == ("default", "paper", *PIXEL_OBSERVATIONS)


@pytest.mark.parametrize(
    "text,match",
    [
        ('algorithm = "ppo-gae"\nlerning_rate = 1.0\n', "unknown key 'lerning_rate'"),
        ('algorithm = "ppo-gae"\n[algo]\nlerning_rate = 1.0\n', "unknown key algo.'lerning_rate'"),
        ('algorithm = "ppo-gae"\n[algo]\nnum_envs = "8"\n', "algo.num_envs must be int"),
        ('algorithm = "ppo-gae"\n[algo]\nnorm_adv = 1\n', "algo.norm_adv must be bool"),
        ('algorithm = "ppo-gae"\n[env]\nreward = "nice"\n', "env.reward must be one of"),
        ('algorithm = "ppo-gae"\n[env]\naction = "continuous"\n', "does not fit ppo-gae"),
        ('algorithm = "ppo-gae"\n[env]\nstart_jitter = [1.0]\n', "pair of numbers"),
        ('algorithm = "ppo-gae"\n[env]\nwind = 3.0\n', "unknown key env.'wind'"),
        ('algorithm = "sac"\n', "unknown algorithm 'sac'"),
        ('algorithm = "ppo-gae"\n[algo\n', "not valid TOML"),
    ],
)
def test_bad_config_files(tmp_path: Path, text: str, match: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=match) as exc:
        load_config(path)
    assert str(path) in one_line(exc)


@pytest.mark.parametrize(
    "item,match",
    [
        ("lerning_rate=1", "unknown key 'lerning_rate'"),
        ("learning_rate", "expected key=value"),
        ("num_envs=two", "num_envs must be int"),
        ("num_envs=2.5", "num_envs must be int"),
        ("norm_adv=maybe", "must be true or false"),
        ("foo.bar=1", "unknown section 'foo'"),
    ],
)
def test_bad_overrides(item: str, match: str) -> None:
    with pytest.raises(ConfigError, match=match) as exc:
        load_config(algorithm="ppo-gae", overrides=[item])
    one_line(exc)


def test_unknown_algorithm(tmp_path: Path) -> None:
    for call in (
        lambda: get_algorithm("sac"),
        lambda: load_config(algorithm="sac"),
        lambda: train(tmp_path, "sac", 100, []),
    ):
        with pytest.raises(ConfigError, match="unknown algorithm 'sac'") as exc:
            call()
        one_line(exc)
    with pytest.raises(ConfigError, match="needs a Discrete action space"):
        ppo_gae.Trainer(
            ppo_gae.Config(num_envs=2), ToyVecEnv(2, action="continuous"), RolloutStats()
        )
    with pytest.raises(ConfigError, match="not divisible"):
        ppo_gae.Trainer(ppo_gae.Config(num_envs=3, num_steps=5), ToyVecEnv(3), RolloutStats())


def test_ppo_gae_samples_from_its_categorical_policy() -> None:
    """The rollout acts through a numpy copy of the actor and samples its softmax."""
    from smass_mj.algos.common import NumpyMLP

    torch.manual_seed(0)
    agent = ppo_gae.Agent(3, 5, 8)
    with torch.no_grad():  # a policy far from uniform, so the frequencies say something
        agent.actor[-1].weight.mul_(1000.0)
    obs = torch.randn(1, 3).repeat(20_000, 1)
    logits = NumpyMLP(agent.actor)(obs.numpy())
    np.testing.assert_allclose(logits, agent.actor(obs).detach().numpy(), rtol=1e-5, atol=1e-6)
    actions = ppo_gae.sample_actions(logits)
    probs = agent.log_policy(obs[:1]).exp()[0].detach()
    assert probs.max() > 0.4 and probs.min() < 0.1
    freq = torch.bincount(torch.from_numpy(actions), minlength=5).double() / len(actions)
    assert torch.allclose(freq, probs.double(), atol=0.015)


# --- what a resume keeps and what it takes from the configuration ----------------------------


def test_a_resume_trains_with_the_overridden_learning_rate(tmp_path: Path) -> None:
    run = train(tmp_path, "ppo-gae", 256, FAST_PPO)
    assert ckpt.load_checkpoint(run / "checkpoint.pt")["trainer"]["optim"]["param_groups"][0][
        "lr"] == pytest.approx(3e-4)
    resume(run, make_toy_vec, steps=512, overrides=["learning_rate=1e-5"], quiet=True)
    saved = ckpt.load_checkpoint(run / "checkpoint.pt")
    assert saved["trainer"]["optim"]["param_groups"][0]["lr"] == pytest.approx(1e-5)
    assert saved["trainer"]["global_step"] == 512


def test_a_resume_refused_for_the_networks_shape_leaves_the_run_resumable(tmp_path: Path) -> None:
    run = train(tmp_path, "ppo-gae", 256, FAST_PPO)
    before = (run / "config.toml").read_bytes()
    with pytest.raises(PolicyError, match="hidden_size") as exc:
        resume(run, make_toy_vec, steps=512, overrides=["algo.hidden_size=64"], quiet=True)
    one_line(exc)
    assert (run / "config.toml").read_bytes() == before  # not rewritten with the override
    resume(run, make_toy_vec, steps=512, quiet=True)
    assert steps_of(run)[-1] == 512


@pytest.mark.parametrize(("edit", "override", "message"), [
    # the same 7 numbers, another meaning: the checkpoint's observation is not the env's
    (lambda s: s["env_kwargs"].update(velocity_obs=True), [], "env.velocity_obs = True"),
    (lambda s: None, ["normalize_obs=false"], "algo.normalize_obs = true"),
])
def test_a_resume_keeps_what_the_checkpoint_observes(tmp_path: Path, edit, override,
                                                     message: str) -> None:
    run = train(tmp_path, "ppo-gae", 256, FAST_PPO)
    saved = ckpt.load_checkpoint(run / "checkpoint.pt")
    edit(saved)
    ckpt.save_checkpoint(run / "checkpoint.pt", saved)
    with pytest.raises(PolicyError, match=message.replace(".", r"\.")) as exc:
        resume(run, make_toy_vec, steps=512, overrides=override, quiet=True)
    one_line(exc)


def test_one_transition_minibatches_with_advantage_normalisation_are_refused(
        tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="needs at least 2 transitions"):
        train(tmp_path, "ppo-gae", 256, ["num_envs=1", "num_steps=32", "num_minibatches=32"])


def test_ddpg_learns_again_only_once_a_resumed_buffer_holds_learning_starts() -> None:
    from smass_mj.algos import ddpg

    cfg = ddpg.Config(num_envs=4, num_steps=16, learning_starts=256, batch_size=32,
                      gradient_steps=2)
    trainer = ddpg.Trainer(cfg, ToyVecEnv(4, seed=0, action="continuous"), RolloutStats(10))
    trainer.reset_envs(0)
    trainer.global_step = 10_000  # as restored from a checkpoint; the buffer starts empty
    fills = []
    while trainer.buffer.size < 320:
        trainer.iterate()
        fills.append((trainer.buffer.size, trainer.critic_steps))
    assert all(steps == 0 for size, steps in fills if size < 256)
    assert fills[-1][1] > 0


def test_a_policy_whose_actor_scale_is_not_its_action_space_is_refused(tmp_path: Path) -> None:
    from safetensors import safe_open

    run = train(tmp_path, "ddpg", 256, ["learning_starts=128", "batch_size=32",
                                        "gradient_steps=2"])
    out = export_policy(run / "checkpoint.pt", tmp_path / "p.safetensors")
    with safe_open(str(out), "pt") as f:
        meta = json.loads(f.metadata()["smass_mj"])
        tensors = {k: f.get_tensor(k) for k in f.keys()}  # noqa: SIM118 - safe_open API
    meta["arch"]["action_low"], meta["arch"]["action_high"] = [-50.0], [50.0]
    bad = tmp_path / "scaled.safetensors"
    save_file(tensors, str(bad), metadata={"smass_mj": json.dumps(meta)})
    with pytest.raises(PolicyError, match="arch.action_low") as exc:
        load_policy(bad)
    one_line(exc)


def test_a_run_too_short_to_learn_says_so(tmp_path: Path, capsys) -> None:
    train(tmp_path, "ddpg", 256, ["learning_starts=1000", "batch_size=32"])
    assert "makes no gradient step" in capsys.readouterr().err
    train(tmp_path, "ddpg", 256, ["learning_starts=128", "batch_size=32"], name="learns")
    assert "makes no gradient step" not in capsys.readouterr().err
