"""The dm_control face of the engine: ``smass_mj.suite.load(scenario, task)``.

``load`` returns a ``dm_control.rl.control.Environment`` whose :class:`Physics` wraps an
:class:`~smass_mj.engine.Engine` with one simulation and whose task is :class:`Navigate`
(static obstacles) or :class:`Colregs` (target ships observed). Dynamics, observations,
reward and termination are the engine's, the same as the gymnasium env's.

``ALL_TASKS`` lists the (scenario, task) pairs of the built-in scenarios, like
``dm_control.suite.ALL_TASKS``: scenarios tagged ``colregs`` (the Imazu set) with the
``colregs`` task, every other one with ``navigate``. :func:`tagged` selects pairs by a
scenario tag (``paper``, ``train``, ``verification``, ``imazu``, ...). docs/dm_control.md.
"""

from __future__ import annotations

import collections
from pathlib import Path
from typing import Any

import numpy as np
from dm_control.rl import control
from dm_env import specs

from smass_mj.paths import SCENARIOS_DIR
from smass_mj.scenarios import ScenarioSource, builtin_names, read_table
from smass_mj.suite.physics import Physics
from smass_mj.suite.tasks import Colregs, Navigate, ShipTask

TASKS: dict[str, type[ShipTask]] = {"navigate": Navigate, "colregs": Colregs}
# control.Environment keywords that would split one decision into several physics steps
_STEPPING_KEYS = ("n_sub_steps", "control_timestep")


class FlatEnvironment(control.Environment):
    """``control.Environment`` with ``flat_observation=True`` whose spec is flat too.

    dm_control flattens the observations (one float32 array ``observations``, the
    task's arrays in order) but returns a task's own ``observation_spec`` unflattened;
    this spec is the flat one: one ``BoundedArray`` with the task's bounds in the same
    order.
    """

    def observation_spec(self) -> collections.OrderedDict[str, specs.BoundedArray]:
        parts = list(super().observation_spec().values())
        low = np.concatenate([np.broadcast_to(p.minimum, p.shape).ravel() for p in parts])
        high = np.concatenate([np.broadcast_to(p.maximum, p.shape).ravel() for p in parts])
        return collections.OrderedDict(observations=specs.BoundedArray(
            low.shape, np.float32, low.astype(np.float32), high.astype(np.float32),
            name=control.FLAT_OBSERVATION_KEY))


def _builtin_tags() -> dict[str, tuple[str, ...]]:
    """Each built-in scenario's tags, read from its file without validating it."""
    return {name: tuple(read_table(SCENARIOS_DIR / f"{name}.toml").get("tags", ()))
            for name in builtin_names()}


_TAGS = _builtin_tags()
ALL_TASKS: tuple[tuple[str, str], ...] = tuple(
    (name, "colregs" if "colregs" in tags else "navigate") for name, tags in _TAGS.items())


def tagged(tag: str) -> tuple[tuple[str, str], ...]:
    """The (scenario, task) pairs of ``ALL_TASKS`` whose scenario carries ``tag``."""
    return tuple(pair for pair in ALL_TASKS if tag in _TAGS[pair[0]])


def load(scenario: str | Path | ScenarioSource, task: str = "navigate",
         task_kwargs: dict[str, Any] | None = None,
         environment_kwargs: dict[str, Any] | None = None) -> control.Environment:
    """A dm_control environment for a scenario (built-in name, TOML file or object).

    Args:
        scenario: what :func:`smass_mj.scenarios.load` accepts.
        task: ``navigate`` or ``colregs`` (see :data:`TASKS`).
        task_kwargs: the task's arguments: ``random`` (seed or ``RandomState``) and the
            gymnasium env's options (``observation``, ``reward``, ``action``,
            ``rudder_rate``, ``start_jitter``, ``target_ship_obs``, ...).
        environment_kwargs: passed to ``control.Environment`` (e.g.
            ``flat_observation=True``); the decision period is the engine's, so
            ``n_sub_steps`` and ``control_timestep`` are refused.

    Raises:
        ValueError: unknown task or refused keyword; ScenarioError for a bad scenario.
    """
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r} (tasks: {', '.join(TASKS)})")
    env_kwargs = dict(environment_kwargs or {})
    refused = [k for k in _STEPPING_KEYS if k in env_kwargs]
    if refused:
        raise ValueError(f"{', '.join(refused)}: one environment step is one engine "
                         f"decision; set the engine's n_substeps in task_kwargs instead")
    task_obj = TASKS[task](**(task_kwargs or {}))
    physics = Physics.from_scenario(str(scenario) if isinstance(scenario, Path) else scenario,
                                    options=task_obj.engine_options,
                                    seed=task_obj.draw_seed())
    kind = FlatEnvironment if env_kwargs.get("flat_observation") else control.Environment
    return kind(physics, task_obj, n_sub_steps=1, **env_kwargs)


__all__ = ["ALL_TASKS", "TASKS", "Colregs", "FlatEnvironment", "Navigate", "Physics", "ShipTask",
           "load",
           "tagged"]
