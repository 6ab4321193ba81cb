"""Evaluation suites: names -> scenario lists, and held-out random layouts.

| suite | scenarios |
| --- | --- |
| ``train`` | Env1, Env2 (the paper's training scenarios) |
| ``generalization`` | Env3-Env10 (the paper's Table 2) |
| ``random`` | ``layouts`` random layouts never used in training |
| ``colregs`` | ``env9-colregs`` (when this install has it) and Imazu 1-22 |
| ``imazu`` | Imazu 1-22 |

Without ``--policy`` each scenario runs its bundled policy
(:func:`smass_mj.policies.default_name`): ``env1``/``env2`` on the training scenarios,
``general`` on Env3-Env10 and random layouts, ``colregs`` on encounter scenarios.

Held-out layouts: layout k of a generator is ``sample(SeedSequence([2**31 - 1, k],
spawn_key=(1,)))``. Training draws its layouts from :class:`~smass_mj.engine.LayoutPool`,
slot k of a pool with seed s being ``sample(SeedSequence([s, k]))`` (empty spawn key), so
no held-out seed sequence equals a training one, whatever the training seed.

Validation layouts, for choosing between training runs without the evaluation scenarios:
layout k of a generator is ``sample(SeedSequence([2**31 - 2, k], spawn_key=(2,)))``,
distinct from both (:func:`validation_layouts`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from smass_mj.errors import ScenarioError
from smass_mj.scenarios import Scenario, ScenarioSource, load

HELD_OUT_ENTROPY = 2**31 - 1
HELD_OUT_SPAWN_KEY = (1,)
VALIDATION_ENTROPY = 2**31 - 2
VALIDATION_SPAWN_KEY = (2,)
DEFAULT_LAYOUTS = 20  # random layouts of the ``random`` suite
IMAZU = tuple(f"imazu{i:02d}" for i in range(1, 23))


@dataclass(frozen=True)
class Suite:
    """A named list of scenarios (built-in names; generators expand to layouts)."""

    name: str
    description: str
    scenarios: tuple[str, ...]


SUITES: dict[str, Suite] = {s.name: s for s in (
    Suite("train", "the paper's training scenarios Env1 and Env2", ("env1", "env2")),
    Suite("generalization", "the paper's verification scenarios Env3-Env10 (Table 2)",
          tuple(f"env{i}" for i in range(3, 11))),
    Suite("random", "random layouts never used in training", ("random",)),
    Suite("colregs", "encounters: env9 with target ships and Imazu 1-22",
          ("env9-colregs",) + IMAZU),
    Suite("imazu", "the Imazu (1987) encounter situations 1-22", IMAZU),
)}


def held_out_layouts(generator: ScenarioSource, n: int) -> list[Scenario]:
    """Layouts 0..n-1 of a generator (``random``, any ``[generator]`` file) from the
    held-out seeds, named ``<name>-<k>``."""
    return [replace(generator.sample(np.random.SeedSequence(
        [HELD_OUT_ENTROPY, k], spawn_key=HELD_OUT_SPAWN_KEY)), name=f"{generator.name}-{k:03d}")
        for k in range(n)]


def validation_layouts(generator: ScenarioSource, n: int) -> list[Scenario]:
    """Layouts 0..n-1 of a generator from the validation seeds, named ``<name>-v<k>``."""
    return [replace(generator.sample(np.random.SeedSequence(
        [VALIDATION_ENTROPY, k], spawn_key=VALIDATION_SPAWN_KEY)), name=f"{generator.name}-v{k:02d}")
        for k in range(n)]


def expand(source: ScenarioSource, layouts: int) -> list[Scenario]:
    """A fixed scenario as itself; a generator as ``layouts`` held-out layouts."""
    if isinstance(source, Scenario):
        return [source]
    return held_out_layouts(source, layouts)


def suite_scenarios(name: str, layouts: int = DEFAULT_LAYOUTS) -> tuple[list[Scenario],
                                                                      list[str]]:
    """The scenarios of suite ``name`` and notices about the ones this install lacks.

    Raises:
        ScenarioError: unknown suite, or not one scenario of it is available.
    """
    if name not in SUITES:
        raise ScenarioError(f"unknown suite {name!r} (suites: {', '.join(SUITES)})")
    if layouts < 1:
        raise ValueError(f"layouts must be at least 1, got {layouts}")
    scenarios: list[Scenario] = []
    notes: list[str] = []
    for item in SUITES[name].scenarios:
        try:
            source = load(item)
        except ScenarioError as e:
            if "unknown scenario" not in str(e):
                raise
            notes.append(f"{item}: not available in this install, skipped")
            continue
        scenarios.extend(expand(source, layouts))
    if not scenarios:
        raise ScenarioError(f"suite {name!r}: none of its scenarios is available")
    return scenarios, notes


__all__ = ["DEFAULT_LAYOUTS", "SUITES", "Suite", "expand", "held_out_layouts",
           "suite_scenarios"]
