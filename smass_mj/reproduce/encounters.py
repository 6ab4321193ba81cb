"""The COLREGs policy on env9-colregs with each encounter labelled (Fig. 34)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from smass_mj.engine import Engine
from smass_mj.episodes import EpisodeRecord, Recorder, one_env, run_episodes
from smass_mj.errors import PolicyError, ScenarioError
from smass_mj.reproduce.experiments import Log, resolve_policy
from smass_mj.reproduce.figures import save_figure
from smass_mj.reproduce.tables import markdown_table, write_csv

ENCOUNTER_SCENARIO = "env9-colregs"


ENCOUNTER_NAMES = {"HEAD_ON": "head-on", "OVERTAKING": "overtaking",
                   "CROSSING_GIVE_WAY": "crossing give-way",
                   "CROSSING_STAND_ON": "crossing stand-on", "OVERTAKEN": "overtaken"}


def encounter_episode(sc: Any, actor: Any, label: str, seed: int
                      ) -> tuple[EpisodeRecord, list[dict]]:
    """One episode of ``actor`` on ``sc`` (the one ``ShipEnv.reset(seed=seed)`` starts):
    its record with the trajectory, and the info of every frame (the reset's, then each
    step's), which carries the latched ``encounters`` and ``colregs_*`` flags."""
    engine, obs = one_env(sc, actor, seed)
    recorder = Recorder(engine, [(0, seed)], label, trajectories=True)
    infos = [engine.info(0)]

    def on_step(e: Engine, reward: np.ndarray, running: np.ndarray) -> None:
        recorder.on_step(e, reward, running)
        infos.append(e.info(0))

    run_episodes(engine, actor, obs, on_step=on_step, on_end=recorder.on_end)
    return recorder.records[0], infos


def encounters(policy_spec: str | None, figures: Path, seed: int, log: Log) -> list[Path]:
    """The COLREGs policy on env9-colregs, each target ship labelled with its encounter
    (the engine's latched class, from the first frame it is not NONE) and the fraction of
    the decisions during it whose rudder command complied with every active encounter."""
    from smass_mj.media.plots import episode_figure
    from smass_mj.scenarios import load

    try:
        sc = load(ENCOUNTER_SCENARIO)
        actor, label = resolve_policy(policy_spec, "colregs")
    except (ScenarioError, PolicyError) as e:
        if policy_spec is not None and isinstance(e, PolicyError):
            raise  # the user's --policy: bad input, not a missing part of this install
        log(f"encounters: skipped ({e})")
        return []
    rec, infos = encounter_episode(sc, actor, label, seed)
    fig = episode_figure(rec, snapshots=6)
    ax = fig.axes[0]
    rows = []
    tr = rec.trajectory
    assert tr is not None
    for k, ts in enumerate(rec.layout.target_ships):
        classes = [info.get("encounters", {}).get(ts.name, "NONE") for info in infos]
        frames = [j for j, c in enumerate(classes) if c != "NONE"]
        situation = ENCOUNTER_NAMES[classes[frames[0]]] if frames else "no encounter"
        ok = [infos[j]["colregs_compliant"] for j in frames[1:]]  # judged actions
        if frames:
            x, y = tr.ships[frames[0]][k][:2]
            ax.annotate(f"{ts.name}: {situation}\n(from t = {tr.time[frames[0]]:.0f} s)",
                        (x, y), xytext=(10, -14), textcoords="offset points", fontsize=7,
                        color="#c92a2a", zorder=9,
                        arrowprops={"arrowstyle": "-", "color": "#c92a2a", "lw": 0.6})
        rows.append({"target_ship": ts.name, "situation": situation,
                     "from_s": tr.time[frames[0]] if frames else math.nan,
                     "to_s": tr.time[frames[-1]] if frames else math.nan,
                     "compliant_fraction": float(np.mean(ok)) if ok else math.nan,
                     "episode_outcome": rec.outcome})
        log(f"{ts.name}: {situation}")
    written = [save_figure(fig, figures / "encounters_env9.png"),
               write_csv(figures / "encounters.csv", rows)]
    table = markdown_table(rows, tuple(rows[0])) if rows else ""
    (figures / "encounters.md").write_text(table, encoding="utf-8")
    log(table)
    return written + [figures / "encounters.md"]
