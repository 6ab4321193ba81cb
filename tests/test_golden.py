"""The engine's behaviour is pinned by golden trajectories (tests/golden.py).

Every case replays fixed seeds and actions through the gymnasium faces and must reproduce
the recorded observations, rewards, episode ends, infos and target-ship poses. On the
machine that wrote the files the replay is bit-identical (``SMASS_GOLDEN_TOL=0``); the
default tolerance, 1e-6 absolute plus relative, allows for another CPU's last-bit
differences in libm and SIMD paths (float32 observations round those to 6e-8), far below
what any change of behaviour produces.

One kind of step is held to a looser bound, CONTACT_TOL: the step where an episode ends
in a collision. Its physics step resolves the hull's contact with the obstacle, and
MuJoCo's releases change that contact response: the files are written with mujoco 4.1,
and 4.2 moves that step's pose, yaw rate, ranges and reward terms by up to 1.1e-4 (the
episodes' ends stay the same and every other step stays within TOL; Env3-Env10 x 20,
Imazu x 5 and 50 random layouts give the same records on both). The next step is a
reset, so the difference never propagates.
"""

import os
from typing import Any

import pytest
from golden import CASES, differences, load, path, record

TOL = float(os.environ.get("SMASS_GOLDEN_TOL", "1e-6"))
CONTACT_TOL = max(TOL, 1e-3)


def collided(step: dict[str, Any]) -> bool:
    """The step ended an episode (of any env, for a vector case) in a collision."""
    c = step.get("info", {}).get("collision", False)  # reset records have no "info"
    return any(c) if isinstance(c, list) else bool(c)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_trajectory_matches_the_golden_file(case):
    assert path(case).is_file(), f"missing {path(case)}: python tests/golden.py --write"
    got, want = record(case), load(case)
    worst = [0.0]
    rest = [k for k in want if k != "steps"]
    diff = differences({k: got.get(k) for k in rest}, {k: want[k] for k in rest}, case.name,
                       worst=worst, tol=TOL)
    assert len(got["steps"]) == len(want["steps"]), "a different number of steps"
    for i, (a, b) in enumerate(zip(got["steps"], want["steps"], strict=True)):
        differences(a, b, f"{case.name}/steps[{i}]", diff, worst,
                    CONTACT_TOL if collided(b) else TOL)
    assert not diff, f"{len(diff)} differences (largest float {worst[0]:.3g}): " + "; ".join(
        diff[:8])


def test_only_collision_steps_get_the_contact_bound():
    steps = load(CASES[0])["steps"]
    ends = [i for i, s in enumerate(steps) if collided(s)]
    assert ends and len(ends) < len(steps) // 20  # a few collision ends among many steps
    assert all(steps[i]["terminated"] and "reset_obs" in steps[i + 1] for i in ends)
