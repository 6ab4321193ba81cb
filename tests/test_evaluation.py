"""The evaluation runner, suites, reports and the eval / suite commands."""

import json
import math

import numpy as np
import pytest
import torch
from safetensors.torch import save_file

from smass_mj.algos.common import mlp
from smass_mj.baselines.scripted import ScriptedPolicy
from smass_mj.cli import main
from smass_mj.engine import LayoutPool
from smass_mj.envs import ShipEnv
from smass_mj.evaluation import COMPLIANCE_THRESHOLD, report, run, suite_scenarios
from smass_mj.evaluation.suites import SUITES, held_out_layouts, validation_layouts
from smass_mj.scenarios import load

RECORD_KEYS = {"scenario", "time_to_goal", "path_length", "path_length_ratio",
               "min_clearance", "rudder_activity"}
FLAGS = ("success", "collision", "timeout")


class Constant:
    """A stub actor: the same discrete action for every observation."""

    env_kwargs: dict = {}

    def __init__(self, action: int) -> None:
        self.action = action

    def act(self, obs, deterministic=True):
        return np.full(len(obs), self.action, dtype=np.int64)


@pytest.fixture(scope="module")
def scripted_eval():
    scenarios = [load("env8"), load("env4"), load("imazu01")]
    return run(scenarios, ScriptedPolicy(), episodes=2, seed=3)


def test_records_rates_and_json_schema(scripted_eval, tmp_path):
    rep = report.build(scripted_eval.records, suite=None, seed=3)
    assert [r["scenario"] for r in rep["scenarios"]] == ["env8", "env4", "imazu01"]
    for rec in rep["scenarios"]:
        assert RECORD_KEYS <= rec.keys() and rec["episodes"] == 2
        assert all(f"{f}_rate" in rec and f not in rec for f in FLAGS)
        assert rec["success_rate"] + rec["collision_rate"] + rec["timeout_rate"] == 1.0
        assert len(rec["runs"]) == 2
    assert "colregs_compliance_rate" in rep["scenarios"][2]
    assert "colregs_compliance_rate" not in rep["scenarios"][0]
    assert rep["episodes"] == 6 and rep["summary"]["episodes"] == 6
    path = tmp_path / "r.json"
    report.write_json(rep, path)
    data = json.loads(path.read_text())  # strict JSON: no NaN
    assert {"scenarios", "summary", "success_rate", "collision_rate", "episodes"} <= data.keys()
    ship_keys = {"min_ship_distance", "min_ship_hull_distance", "min_ship_clearance",
                 "ship_domain_violation", "ship_domain_time", "min_domain_ratio"}
    env8, imazu = data["scenarios"][0], data["scenarios"][2]
    for run_ in env8["runs"]:  # every record carries the ship keys: null without ships
        assert ship_keys <= run_.keys() and all(run_[k] is None for k in ship_keys)
    assert all(imazu["runs"][0][k] is not None for k in ship_keys)
    for group in (env8, data["summary"]):
        assert {"ship_s1_rate", "min_ship_distance_median", "min_domain_ratio"} <= group.keys()
    assert env8["ship_s1_rate"] is None and data["summary"]["ship_s1_rate"] is not None
    md = report.markdown(rep)
    assert "| env8 |" in md and "| all |" in md


def test_single_episode_records_have_booleans(scripted_eval):
    one = [r for r in scripted_eval.records if r.episode == 0]
    rep = report.build(one, suite=None, seed=3)
    for rec in rep["scenarios"]:
        assert all(isinstance(rec[f], bool) for f in FLAGS)
        assert sum(rec[f] for f in FLAGS) == 1
    assert isinstance(rep["scenarios"][2]["colregs_compliant"], bool)
    assert "colregs_compliant" not in rep["scenarios"][0]


def test_path_ratio_of_successful_episodes(scripted_eval):
    wins = [r for r in scripted_eval.records if r.success]
    assert wins, "the scripted controller should reach the targets of env8/env4"
    for r in wins:
        assert r.path_length_ratio == pytest.approx(r.path_length / r.shortest_path)
        # >= 1 up to the target radius (0.35 u) and passes closer than S1
        assert 0.9 <= r.path_length_ratio < 1.5
        assert r.time_to_goal == r.time
    for r in scripted_eval.records:
        if not r.success:
            assert math.isnan(r.path_length_ratio) and math.isnan(r.time_to_goal)


def test_batching_does_not_change_episodes_and_failures_replay(scripted_eval):
    """Seeds depend on (seed, scenario, episode) only; ShipEnv replays each episode."""
    alone = run([load("env4")], ScriptedPolicy(), episodes=2, seed=3, max_envs=1).records
    batched = [r for r in scripted_eval.records if r.scenario == "env4"]
    assert [(r.time, r.path_length, r.success) for r in alone] == \
        [(r.time, r.path_length, r.success) for r in batched]
    rec = scripted_eval.records[0]
    env = ShipEnv(rec.layout, seed=rec.seed)
    obs, _ = env.reset(seed=rec.seed)
    policy = ScriptedPolicy()
    done = False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.act(obs))
        done = terminated or truncated
    assert info["is_success"] == rec.success and info["time"] == pytest.approx(rec.time)
    assert info["path_length"] == pytest.approx(rec.path_length)


def test_colregs_compliance_follows_the_judge():
    """Imazu 1 is head-on: a starboard turn gives way, a port turn violates Rule 14."""
    sc = [load("imazu01")]
    starboard = run(sc, Constant(4), seed=0).records[0]
    port = run(sc, Constant(0), seed=0).records[0]
    assert starboard.encounter_steps > 0 and port.encounter_steps > 0
    assert starboard.colregs_fraction == 1.0 and starboard.colregs_compliant is True
    # inside close quarters (1.5 u) any command complies (Rule 17(b)), so not 0
    assert port.colregs_fraction < COMPLIANCE_THRESHOLD and port.colregs_compliant is False
    env3 = run([load("env3")], Constant(2), seed=0).records[0]
    assert env3.colregs_compliant is None and "colregs_compliant" not in env3.as_dict()


def test_validation_layouts_are_neither_training_nor_held_out_ones():
    generator = load("train-open")
    validation = validation_layouts(generator, 3)
    assert [sc.name for sc in validation] == ["train-open-v00", "train-open-v01",
                                              "train-open-v02"]
    layouts = {sc.obstacles for sc in validation}
    assert len(layouts) == 3
    assert not layouts & {sc.obstacles for sc in held_out_layouts(generator, 3)}
    pool = LayoutPool(generator, size=3, seed=0)
    rng = np.random.default_rng(0)
    for _ in range(12):
        pool.draw(rng)
    assert not {sc.obstacles for sc in pool.layouts.values()} & layouts


def test_random_suite_layouts_are_held_out():
    generator = load("random")
    held_out = held_out_layouts(generator, 3)
    assert [sc.name for sc in held_out] == ["random-000", "random-001", "random-002"]
    assert held_out == held_out_layouts(generator, 3)  # deterministic
    layouts = {sc.obstacles for sc in held_out}
    assert len(layouts) == 3
    for train_seed in (0, 1, 2**31 - 1):  # even the held-out entropy as a training seed
        pool = LayoutPool(generator, size=3, seed=train_seed)
        rng = np.random.default_rng(0)
        for _ in range(12):
            pool.draw(rng)
        assert len(pool.layouts) == 3
        assert not {sc.obstacles for sc in pool.layouts.values()} & layouts
    scenarios, notes = suite_scenarios("random", layouts=2)
    assert [sc.name for sc in scenarios] == ["random-000", "random-001"] and not notes


def test_suites_and_missing_scenarios():
    assert set(SUITES) == {"train", "generalization", "random", "colregs", "imazu"}
    gen, _ = suite_scenarios("generalization")
    assert [sc.name for sc in gen] == [f"env{i}" for i in range(3, 11)]
    imazu, _ = suite_scenarios("imazu")
    assert len(imazu) == 22 and all(sc.target_ships for sc in imazu)
    colregs, notes = suite_scenarios("colregs")
    assert colregs[-22:] == imazu
    assert len(colregs) == 23 or any("env9-colregs" in n for n in notes)


def test_suite_command_writes_json_and_markdown(tmp_path, capsys):
    out, md = tmp_path / "imazu.json", tmp_path / "imazu.md"
    assert main(["suite", "imazu", "--policy", "scripted", "--json", str(out),
                 "--markdown", str(md)]) == 0
    data = json.loads(out.read_text())
    assert data["suite"] == "imazu" and len(data["scenarios"]) == 22
    for rec in data["scenarios"]:
        assert RECORD_KEYS | set(FLAGS) | {"colregs_compliant"} <= rec.keys()
        assert isinstance(rec["colregs_compliant"], bool)
    assert "imazu22" in capsys.readouterr().out and "| imazu01 |" in md.read_text()


def test_eval_command_top_level_rates(tmp_path):
    out = tmp_path / "e.json"
    assert main(["eval", "env8", "random", "--policy", "scripted", "--episodes", "2",
                 "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["episodes"] == 4  # env8 twice, two held-out layouts once each
    assert 0.0 <= data["success_rate"] <= 1.0 and 0.0 <= data["collision_rate"] <= 1.0
    names = [r["scenario"] for r in data["scenarios"]]
    assert names == ["env8", "random-000", "random-001"]


def _policy_file(path, obs_dim):
    """A valid policy file for an observation size the envs do not have."""
    net = mlp(obs_dim, 5, [8])
    tensors = {f"actor.{k}": v.contiguous() for k, v in net.state_dict().items()}
    tensors["obs_norm.mean"] = torch.zeros(obs_dim, dtype=torch.float64)
    tensors["obs_norm.var"] = torch.ones(obs_dim, dtype=torch.float64)
    meta = {"format": "smass-mj-policy", "version": 1, "algorithm": "ppo-gae",
            "obs_dim": obs_dim, "action_space": {"type": "discrete", "n": 5},
            "env_kwargs": {}, "scenario": "env1",
            "arch": {"head": "categorical", "hidden": [8], "obs_dim": obs_dim,
                     "action_dim": 5},
            "obs_norm": {"enabled": True, "clip": 10.0, "eps": 1e-8}, "global_step": 0}
    save_file(tensors, str(path), metadata={"smass_mj": json.dumps(meta)})
    return path


@pytest.mark.parametrize("argv, words", [
    (["eval", "nosuch", "--policy", "scripted"], "unknown scenario"),
    (["suite", "nosuch", "--policy", "scripted"], "unknown suite"),
    (["eval", "env1", "--policy", "{tmp}/missing.pt"], "no such"),
    (["eval", "env1", "--policy", "{tmp}/corrupt.pt"], "corrupt.pt"),
    (["eval", "env1", "--policy", "{tmp}/small.safetensors"], "observation size"),
    (["eval", "env1", "--policy", "scripted", "--episodes", "0"], "--episodes"),
    (["eval", "env1", "env1", "--policy", "scripted"], "more than once"),
])
def test_bad_input_is_one_line_and_exit_2(argv, words, tmp_path, capsys):
    (tmp_path / "corrupt.pt").write_bytes(b"not a checkpoint")
    _policy_file(tmp_path / "small.safetensors", obs_dim=10)
    code = main([a.format(tmp=tmp_path) for a in argv])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and words in err, err


def test_videos_of_failures(tmp_path, capsys):
    pytest.importorskip("smass_mj.media.video")
    from smass_mj.render.gl import GLBackendError, select_backend

    try:
        select_backend()
    except GLBackendError as e:
        pytest.skip(str(e))
    videos = tmp_path / "videos"
    # the scripted controller ignores target ships: imazu02's crossing ship hits it
    assert main(["eval", "imazu02", "--policy", "scripted", "--videos", str(videos)]) == 0
    assert "(collision)" in capsys.readouterr().err
    files = list(videos.glob("*.mp4"))
    assert [f.name for f in files] == ["imazu02-ep0.mp4"] and files[0].stat().st_size > 1000


def test_no_s1_path_through_a_narrow_gap_gives_no_reference(tmp_path) -> None:
    """A 0.8 u gap (S1 = 0.5 u needs 1 u): the planner's fallback path keeps less than
    S1, so the records carry no shortest_path, ratio or 'shorter' flag."""
    from smass_mj.episodes import reference_length

    path = tmp_path / "gap.toml"
    path.write_text('name = "gap"\ntime_limit = 40.0\n[arena]\nx = [-8.0, 8.0]\n'
                    'y = [-8.0, 8.0]\n[start]\nposition = [-4.0, 0.0]\n[[targets]]\n'
                    'position = [4.0, 0.0]\n'
                    + "".join(f'[[obstacles]]\ntype = "box"\ncenter = [0.0, {y}]\n'
                              'half_size = [0.2, 4.0]\n' for y in (4.4, -4.4)))
    sc = load(path)
    assert math.isnan(reference_length(sc))
    rec = run([sc], Constant(2), start_jitter=(0.0, 0.0)).records[0]
    assert rec.success  # straight through the gap
    assert math.isnan(rec.shortest_path) and math.isnan(rec.path_length_ratio)


def test_the_default_policy_follows_what_a_scenario_holds():
    from smass_mj.policies import default_name

    assert default_name("my-crossing", with_ships=True) == "colregs"
    assert default_name("env1", with_ships=True) == "colregs"
    assert default_name("my-layout") == "general" and default_name("env2") == "env2"
    assert default_name("imazu07") == "colregs"
