"""The vector face: one batched engine, SAME_STEP autoreset, final observations, equality
with the single env."""

import gymnasium as gym
import numpy as np
import pytest

import smass_mj  # noqa: F401
from smass_mj.envs import ShipEnv, ShipVectorEnv, make_vec


def test_make_vec_returns_the_projects_vector_env():
    venv = gym.make_vec("smass_mj/Ship-v0", num_envs=4, vectorization_mode="vector_entry_point",
                        scenario="env1")
    assert isinstance(venv.unwrapped, ShipVectorEnv)
    assert venv.observation_space.shape == (4, 30)
    assert venv.unwrapped.model.nq == 3 and venv.unwrapped.n_substeps == 2
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP


def test_trajectory_equals_the_single_env():
    """Sub-env 0 of the batch follows the single env exactly for the same seed/actions."""
    rng = np.random.default_rng(1)
    actions = rng.integers(0, 5, size=(120, 3))
    single = ShipEnv("env2")
    obs1, _ = single.reset(seed=11)
    venv = make_vec("env2", 3)
    obsv, _ = venv.reset(seed=11)
    assert np.array_equal(obs1, obsv[0])
    for a in actions:
        o1, r1, te1, tr1, _ = single.step(int(a[0]))
        ov, rv, tev, trv, info = venv.step(a)
        if te1 or tr1:
            assert np.array_equal(o1, info["final_obs"][0]) and (tev[0] or trv[0])
            o1, _ = single.reset()
        assert np.array_equal(o1, ov[0])
        assert r1 == rv[0] and te1 == tev[0] and tr1 == trv[0]


def test_same_step_autoreset_and_final_observation():
    venv = make_vec("env1", 4, start_jitter=(0.0, 0.0))
    obs, _ = venv.reset(seed=0)
    start = obs.copy()
    ended = None
    for _ in range(200):
        obs, r, te, tr, info = venv.step(np.full(4, 2))  # straight: hits an obstacle
        if (te | tr).any():
            ended = info
            break
    assert ended is not None
    mask = ended["_final_obs"]
    assert mask.dtype == bool and mask.any()
    fi = ended["final_info"]
    assert fi["collision"][mask].all() and fi["episode_length"][mask].min() > 0
    # the returned observation is already the next episode's first one
    assert np.allclose(obs[mask], start[mask])
    assert not np.allclose(ended["final_obs"][mask], obs[mask])
    assert np.all(ended["final_obs"][~mask] == 0)
    # top-level infos of the reset sub-envs are their new episode's (gymnasium SAME_STEP)
    assert np.all(ended["time"][mask] == 0) and np.all(ended["episode_length"][mask] == 0)
    assert not ended["collision"][mask].any()
    assert np.all(ended["time"][~mask] > 0)
    assert np.all(fi["time"][mask] > 0)


def test_mixed_scenarios_and_fresh_random_layouts_without_rebuild():
    venv = make_vec(["env1", "random"], 4, layout_pool=64)
    venv.reset(seed=2)
    eng = venv.engine
    model = eng.model
    names = [s.name for s in eng.scenarios]
    assert names == ["env1", "random", "env1", "random"]
    seen = {id(eng.scenarios[1])}
    rng = np.random.default_rng(0)
    for _ in range(300):
        venv.step(rng.integers(0, 5, 4))
        seen.add(id(eng.scenarios[1]))
        seen.add(id(eng.scenarios[3]))
    assert len(seen) > 2  # new layouts were drawn on reset
    assert eng.model is model


def test_bad_actions_and_seeds():
    venv = make_vec("env1", 3)
    venv.reset(seed=0)
    for bad in ([0, 1], [0, 1, 7], [0.5, 1, 2], np.zeros((3, 1))):
        with pytest.raises(ValueError):
            venv.step(np.array(bad))
    with pytest.raises(ValueError):
        venv.reset(seed=[1, 2])


def test_a_list_of_seeds_gives_each_sub_env_the_single_envs_episode():
    """reset(seed=[s0, s1]): sub-env i runs what ShipEnv.reset(seed=s_i) runs, as
    gymnasium's own vector envs do."""
    venv = make_vec("random", 2)
    obs, _ = venv.reset(seed=[11, 22])
    actions = np.array([[2, 3], [1, 2], [4, 0], [2, 2]])
    steps = [venv.step(a)[0] for a in actions]
    for i, seed in enumerate((11, 22)):
        env = ShipEnv("random")
        first, _ = env.reset(seed=seed)
        assert np.array_equal(first, obs[i])
        for a, want in zip(actions[:, i], steps, strict=True):
            assert np.array_equal(env.step(int(a))[0], want[i])


def test_autoreset_agrees_with_gymnasiums_sync_vector_env():
    """Without start jitter, the batched env and gymnasium's SyncVectorEnv (SAME_STEP) over
    the single env return the same observations, rewards, flags, final observations and
    infos, including after episodes end and restart."""
    n, kw = 3, {"start_jitter": (0.0, 0.0)}
    ours = make_vec("env1", n, **kw)
    theirs = gym.vector.SyncVectorEnv([lambda: ShipEnv("env1", **kw) for _ in range(n)],
                                      autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    o1, _ = ours.reset(seed=0)
    o2, _ = theirs.reset(seed=0)
    assert np.array_equal(o1, o2)
    rng = np.random.default_rng(3)
    restarts = 0
    for _ in range(150):
        a = rng.integers(0, 5, n)
        o1, r1, te1, tr1, i1 = ours.step(a)
        o2, r2, te2, tr2, i2 = theirs.step(a)
        assert np.array_equal(o1, o2) and np.array_equal(r1, r2)
        assert np.array_equal(te1, te2) and np.array_equal(tr1, tr2)
        for key in ("time", "episode_length", "collision", "is_success", "min_clearance"):
            assert np.array_equal(i1[key], i2[key]), key
        done = te1 | tr1
        if done.any():
            restarts += int(done.sum())
            assert np.array_equal(i1["_final_obs"], i2["_final_obs"])
            for i in np.flatnonzero(done):
                assert np.array_equal(i1["final_obs"][i], i2["final_obs"][i])
                assert i1["final_info"]["episode_length"][i] == \
                    i2["final_info"]["episode_length"][i]
                assert i1["final_info"]["collision"][i] == i2["final_info"]["collision"][i]
    assert restarts > 0


def test_bench_measures_every_configuration_in_interleaved_rounds():
    from smass_mj.bench import run_bench

    seen: list[str] = []
    result = run_bench(sizes=(1,), seconds=0.05, repeats=2, progress=seen.append)
    assert [s.split(":")[0] for s in seen] == ["round 1/2"] * 5 + ["round 2/2"] * 5 + [
        "paired 1/2", "paired 2/2"] * 3  # vector/raw, vector/sync at 1, vector-sea/vector
    kinds = {(r["kind"], r["num_envs"]) for r in result["rows"]}
    assert kinds == {("raw", 1), ("vector", 1), ("single", 1), ("sync", 16),
                     ("vector-sea", 1)}
    rates = {}
    for r in result["rows"]:
        assert len(r["rates"]) == 2 and all(rate > 0 for rate in r["rates"])
        assert r["median_steps_per_s"] == pytest.approx(np.median(r["rates"]))
        rates[r["kind"], r["num_envs"]] = r["rates"]
    assert result["ratios"]["vector_16_over_sync_16"] is None  # no vector run at N = 16
    # ratios: the median of paired runs, and the ratio of the rows' medians beside it
    paired = result["ratios_paired"]["vector_1_over_raw_1"]
    assert len(paired) == 2 and all(0 < x < 10 for x in paired)
    assert result["ratios"]["vector_1_over_raw_1"] == pytest.approx(np.median(paired))
    assert result["ratios_of_medians"]["vector_1_over_raw_1"] == pytest.approx(
        np.median(rates["vector", 1]) / np.median(rates["raw", 1]))


def test_bench_runs_the_configurations_of_each_ratio_side_by_side():
    from smass_mj.bench import plan_round

    plan = plan_round((1, 16, 64, 256))
    assert sorted(plan) == sorted([("raw", n) for n in (1, 16, 64, 256)]
                                  + [("vector", n) for n in (1, 16, 64, 256)]
                                  + [("sync", 16), ("single", 1), ("vector-sea", 256)])
    for a, b in ((("vector", 256), ("raw", 256)), (("vector", 16), ("sync", 16)),
                 (("vector-sea", 256), ("vector", 256))):
        assert abs(plan.index(a) - plan.index(b)) == 1


def test_batch_reset_writes_the_default_state_rows():
    """BatchBackend.reset writes the model's default integration state into the reset
    simulations' rows: the same rows Batch.reset leaves, the others untouched."""
    import mujoco

    from smass_mj.bench import _actions

    venv = make_vec(["env1", "env2", "random"], 6, seed=0)
    venv.reset(seed=0)
    for a in _actions(6, 20):
        venv.step(a)
    backend = venv.engine.backend
    before = backend.batch.state.copy()
    ids = np.array([1, 4])
    backend.reset(ids)
    ours = backend.batch.state.copy()
    backend.batch.state[:] = before
    backend.batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
    np.testing.assert_array_equal(ours, backend.batch.state)
    np.testing.assert_array_equal(ours[[0, 2, 3, 5]], before[[0, 2, 3, 5]])
    assert not np.array_equal(ours[1], before[1])


def test_direct_rollout_equals_batch_rollout():
    """The engine's physics call (straight to the batch's C entry point) leaves the same
    states and contact counts as the public ``Batch.rollout`` with the same plan, and
    the planned forces are applied substep by substep: the same states as ``Batch.step``
    with ``qfrc_applied`` set before each substep."""
    from smass_mj.bench import _actions
    from smass_mj.dynamics import steer
    from smass_mj.stages.command import command

    envs = [make_vec(["env1", "random"], 4, seed=1) for _ in range(3)]
    for v in envs:
        v.reset(seed=1)
    envs[1].engine.backend.calls.direct = False
    assert envs[0].engine.backend.calls.direct
    plan = None
    for a in _actions(4, 40, seed=2):
        for v in envs:
            e = v.engine
            command(e.state, e.params, a)
            steer(e.state.hulls.command, e.state.hulls.rudder, e.params.max_rudder_step,
                  e.params.moment_per_rad, e.state.buffers.plan)
        plan = envs[0].engine.state.buffers.plan
        assert all(np.array_equal(plan, v.engine.state.buffers.plan) for v in envs)
        contacts = [np.zeros((4, plan.shape[1]), dtype=np.int32) for _ in range(2)]
        envs[0].engine.backend.advance(plan, contacts[0])
        envs[1].engine.backend.advance(plan, contacts[1])
        np.testing.assert_array_equal(contacts[0], contacts[1])
        stepped = envs[2].engine.backend
        for k in range(plan.shape[1]):
            stepped.qfrc_applied[:] = plan[:, k]
            stepped.batch.step()
    assert np.any(plan != 0)
    states = [v.engine.backend.batch.state for v in envs]
    np.testing.assert_array_equal(states[0], states[1])
    np.testing.assert_array_equal(states[0], states[2])


def test_engine_reset_rejects_bad_env_ids():
    """Engine.reset takes sorted, unique, in-range env ids (the rays' C entry point reads
    them unchecked); anything else is a clear ValueError, the state untouched."""
    import pytest

    from smass_mj.engine import Engine

    e = Engine("env1", 4, seed=0)
    before = e.backend.batch.state.copy()
    for bad in ([2, 0], [1, 1], [4], [-1], [[0, 1]]):
        with pytest.raises(ValueError, match="sorted, unique"):
            e.reset(bad)
    np.testing.assert_array_equal(before, e.backend.batch.state)
    assert e.reset([]).shape == (0, e.observation_space.shape[0])


def _env1(time_limit: float):
    from dataclasses import replace

    from smass_mj.scenarios import load

    return replace(load("env1"), time_limit=time_limit)


def _episodes(venv, steps: int, action: int = 2) -> list[list[list[bytes]]]:
    """Each sub-env's episodes as lists of observations (bytes), first to last."""
    from gymnasium.vector import AutoresetMode

    obs, _ = venv.reset(seed=4)
    n = venv.num_envs
    done_eps: list[list[list[bytes]]] = [[] for _ in range(n)]
    current = [[o.tobytes()] for o in obs]
    started = np.zeros(n, dtype=bool)  # NEXT_STEP: this step's obs starts an episode
    for _ in range(steps):
        obs, _, term, trunc, infos = venv.step(np.full(n, action))
        for i in range(n):
            if venv.autoreset_mode == AutoresetMode.SAME_STEP and (term[i] or trunc[i]):
                current[i].append(infos["final_obs"][i].tobytes())
                done_eps[i].append(current[i])
                current[i] = [obs[i].tobytes()]
            elif started[i]:
                current[i] = [obs[i].tobytes()]
            else:
                current[i].append(obs[i].tobytes())
                if term[i] or trunc[i]:
                    done_eps[i].append(current[i])
        started = (term | trunc) if venv.autoreset_mode == AutoresetMode.NEXT_STEP else \
            np.zeros(n, dtype=bool)
    return done_eps


def test_next_step_autoreset_runs_the_same_episodes_one_step_later():
    """NEXT_STEP: the ended episode's last observation comes at its last step, the next
    step is the new episode's reset (action ignored, reward 0, no flag); every sub-env's
    episodes are those of SAME_STEP (still water: no random numbers per step)."""
    short = _env1(6.0)
    same = _episodes(make_vec(short, 3), 120)
    nxt = make_vec(short, 3, autoreset_mode="next_step")
    assert nxt.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    later = _episodes(nxt, 123)
    for a, b in zip(same, later, strict=True):
        assert len(b) >= len(a) >= 3
        assert a == b[:len(a)]
    nxt.reset(seed=0)
    while True:
        _, reward, term, trunc, _ = nxt.step(np.full(3, 4))
        if (term | trunc).any():
            break
    ended = term | trunc
    _, reward, term, trunc, info = nxt.step(np.full(3, 4))
    assert (reward[ended] == 0).all() and not (term | trunc)[ended].any()
    assert (info["time"][ended] == 0).all() and (info["time"][~ended] > 0).all()


def test_gymnasiums_vector_observation_wrappers_run_in_next_step_mode():
    from gymnasium.wrappers import vector as vw

    with pytest.raises(ValueError, match="autoreset_mode"):
        vw.NormalizeObservation(make_vec("env1", 2))
    venv = vw.NormalizeObservation(make_vec("env1", 2, autoreset_mode="NextStep"))
    venv.reset(seed=0)
    for _ in range(40):
        obs, *_ = venv.step(np.full(2, 3))
    assert np.isfinite(obs).all()
    via_make = gym.make_vec("smass_mj/Ship-v0", num_envs=2,
                            vectorization_mode="vector_entry_point",
                            autoreset_mode=gym.vector.AutoresetMode.NEXT_STEP)
    assert via_make.unwrapped.autoreset_mode == gym.vector.AutoresetMode.NEXT_STEP


def test_disabled_autoreset_resets_only_the_masked_sub_envs():
    venv = make_vec(_env1(1.0), 3, autoreset_mode="disabled")
    obs0, _ = venv.reset(seed=1)
    for _ in range(5):
        _, _, term, trunc, info = venv.step(np.full(3, 2))
    assert trunc.all()  # 1 s: every episode ends, none is reset
    with pytest.raises(RuntimeError, match=r"sub-env\(s\) \[0, 1, 2\] ended"):
        venv.step(np.full(3, 2))
    obs, info = venv.reset(options={"reset_mask": np.array([True, False, True])})
    assert info["time"].tolist() == [0.0, 1.0, 0.0]
    assert np.array_equal(obs[1], venv.engine.observe()[1])
    with pytest.raises(RuntimeError, match=r"\[1\] ended"):
        venv.step(np.full(3, 2))
    stream = venv.engine.rngs[1]
    venv.reset(seed=9, options={"reset_mask": np.array([False, True, False])})
    assert venv.engine.rngs[1] is not stream  # the masked one reseeded, the others not
    kept = [venv.engine.rngs[0], venv.engine.rngs[2]]
    venv.reset(seed=9, options={"reset_mask": np.array([False, True, False])})
    assert [venv.engine.rngs[0], venv.engine.rngs[2]] == kept
    venv.step(np.full(3, 2))
    for bad in (np.array([True, False]), np.array([1, 0, 1])):
        with pytest.raises(ValueError, match="reset_mask must be"):
            venv.reset(options={"reset_mask": bad})
    with pytest.raises(ValueError, match="for autoreset_mode DISABLED"):
        make_vec("env1", 2).reset(options={"reset_mask": np.ones(2, bool)})


def test_vector_env_arguments_it_cannot_honour_are_refused():
    with pytest.raises(ValueError, match="renders no frames"):
        gym.make_vec("smass_mj/Ship-v0", num_envs=2, vectorization_mode="vector_entry_point",
                     render_mode="rgb_array")
    with pytest.raises(ValueError, match="autoreset_mode must be one of"):
        make_vec("env1", 2, autoreset_mode="sometimes")
    with pytest.raises(TypeError, match="unknown env option.*'time_limit'.*takes scenario"):
        make_vec("env1", 2, time_limit=5.0)
    venv = make_vec("env1", 2)
    venv.reset(seed=7)
    assert venv.np_random_seed == 7
