"""Bundled policies and how a ``--policy`` argument becomes something that acts.

:func:`load` (``spec``, scenario) gives the actor and its label:

- ``None``: the bundled policy that suits the scenario (``env1``/``env2`` for those,
  ``colregs`` for encounter scenarios, ``general`` otherwise);
- a bundled name (``env1``, ``env2``, ``general``, ``colregs``): ``policies/NAME.safetensors``;
- ``scripted``: the reactive goal-seeking controller (no learning);
- ``apf``, ``vo``, ``planner``: the classical baselines (:mod:`smass_mj.baselines`);
- a path: a policy file, a checkpoint (``.pt``) or a run directory.

Every actor has ``act(obs) -> actions`` and ``env_kwargs`` (the observation/action
presets it was trained with, which the env must be built with); see
:class:`smass_mj.episodes.Actor`.
"""

from __future__ import annotations

import sys
from pathlib import Path

from smass_mj.baselines import BASELINES
from smass_mj.baselines import make as make_baseline
from smass_mj.episodes import Actor
from smass_mj.errors import PolicyError
from smass_mj.paths import POLICIES_DIR

BUNDLED = ("env1", "env2", "general", "colregs", "robust", "colregs-safe")

__all__ = ["BUNDLED", "Actor", "bundled_path", "default_name", "load"]


def default_name(scenario: str, with_ships: bool = False) -> str:
    """The bundled policy used for a scenario when none is given: ``colregs`` where there
    are target ships (``with_ships``, or a name that says so), else ``general`` (``env1``
    and ``env2`` for those)."""
    if scenario in ("env1", "env2") and not with_ships:
        return scenario
    if with_ships or scenario.startswith("imazu") or "colregs" in scenario:
        return "colregs"
    return "general"


def bundled_path(name: str) -> Path:
    return POLICIES_DIR / f"{name}.safetensors"


def load(spec: str | Path | None, scenario: str = "", *,
         scripted_fallback: bool = False, with_ships: bool = False) -> tuple[Actor, str]:
    """The actor for ``--policy`` ``spec`` on ``scenario`` and its label (the spec, or the
    bundled policy's name). With ``scripted_fallback``, a missing bundled policy gives the
    scripted controller, with a notice on stderr.

    Raises:
        PolicyError: no such policy, or it cannot be loaded.
    """
    from smass_mj.training.policy import load_policy

    if spec is None:
        name = default_name(Path(scenario).stem if scenario else "", with_ships)
        if not bundled_path(name).is_file():
            error = PolicyError(f"no bundled policy {name!r} for scenario {scenario!r} in "
                                f"this install; train one (docs/training.md) or pass --policy")
            if not scripted_fallback:
                raise error
            print(f"note: {error}; using the scripted controller", file=sys.stderr)
            spec = "scripted"
        else:
            return load_policy(bundled_path(name)), name
    if not str(spec).strip():  # Path("") is ".", the working directory
        raise PolicyError("--policy is empty: give a bundled name, a run directory or a "
                          "policy file")
    if str(spec) == "scripted":
        from smass_mj.baselines.scripted import ScriptedPolicy

        return ScriptedPolicy(), "scripted"
    if str(spec) in BASELINES:
        return make_baseline(str(spec)), str(spec)
    if str(spec) in BUNDLED:
        path = bundled_path(str(spec))
        if not path.is_file():
            raise PolicyError(f"bundled policy {spec!r} is not in this install ({path})")
        return load_policy(path), str(spec)
    path = Path(spec)
    if not path.exists():
        raise PolicyError(f"{spec}: no such policy, checkpoint or run directory (bundled: "
                          f"{', '.join(BUNDLED)}; baselines: scripted, "
                          f"{', '.join(BASELINES)})")
    return load_policy(path), str(spec)
