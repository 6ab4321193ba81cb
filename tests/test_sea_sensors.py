"""Sensor noise, delays, update rates and random streams: statistics match parameters."""

from __future__ import annotations

import math

import numpy as np
import pytest

from smass_mj.sea.delay import DelayLine, SampleHold
from smass_mj.sea.frames import add_to_plan, body_to_world
from smass_mj.sea.sensors import noisy_pose, noisy_ranges, target_reports
from smass_mj.sea.streams import RandomStreams, children

BEAMS, RANGE = 24, 4.5


def ranges_many(true: np.ndarray, seed: int, ticks: int = 1, **kw: float) -> np.ndarray:
    """``ticks`` scans of ``true`` (E, B) ranges, stacked (ticks * E, B)."""
    streams = RandomStreams(true.shape[0], BEAMS, BEAMS)
    for e in range(true.shape[0]):
        streams.seed(e, [seed, e])
    p = dict(rel=0.0, floor=0.0, p_drop=0.0, p_false=0.0) | kw
    scans = []
    for _ in range(ticks):
        normal, uniform = streams.draw()
        out = np.empty_like(true)
        noise = np.tile([p["rel"], p["floor"], p["p_drop"], p["p_false"]], (len(true), 1))
        noisy_ranges(true, RANGE, noise, normal, uniform, out)
        scans.append(out)
    return np.concatenate(scans)


def test_perfect_rangefinder_reads_the_truth() -> None:
    true = np.random.default_rng(0).uniform(0.1, RANGE, (50, BEAMS))
    np.testing.assert_array_equal(ranges_many(true, 0), true)


def test_range_noise_is_proportional_to_range() -> None:
    true = np.full((100, BEAMS), 2.0)
    true[:, 12:] = 1.0
    got = ranges_many(true, 1, ticks=40, rel=0.02, floor=0.005)
    err = got - np.tile(true, (40, 1))
    assert err[:, :12].std() == pytest.approx(0.02 * 2.0 + 0.005, rel=0.02)
    assert err[:, 12:].std() == pytest.approx(0.02 * 1.0 + 0.005, rel=0.02)
    assert abs(err.mean()) < 1e-3


def test_a_beam_without_an_echo_stays_a_miss_under_range_noise() -> None:
    """No phantom echo just inside the range: noise acts on echoes only."""
    true = np.full((100, BEAMS), RANGE)
    true[:, :6] = 2.0
    got = ranges_many(true, 5, ticks=40, rel=0.02, floor=0.005)
    assert np.all(got[:, 6:] == RANGE)
    assert got[:, :6].std() == pytest.approx(0.045, rel=0.05)


def test_dropouts_and_false_returns_happen_at_their_rates() -> None:
    true = np.full((100, BEAMS), 3.0)
    got = ranges_many(true, 2, ticks=50, p_drop=0.05)
    assert np.mean(got == RANGE) == pytest.approx(0.05, abs=0.004)
    assert np.all((got == RANGE) | (got == 3.0))
    got = ranges_many(true, 3, ticks=50, p_false=0.1)
    # a false echo shows only when nearer than the true one: P = 0.1 * 3.0 / 4.5, and its
    # range is uniform below the true one
    assert np.mean(got < 3.0) == pytest.approx(0.1 * 3.0 / 4.5, abs=0.004)
    assert np.all(got <= 3.0)
    assert got[got < 3.0].mean() == pytest.approx(1.5, abs=0.05)
    both = ranges_many(true, 4, ticks=50, p_drop=0.05, p_false=0.1)
    assert np.mean(both == RANGE) == pytest.approx(0.05, abs=0.004)
    assert np.mean(both < 3.0) == pytest.approx(0.1 * 3.0 / 4.5, abs=0.004)


def test_pose_noise_has_its_std() -> None:
    n = 20000
    streams = RandomStreams(n, 4, 0, numbers=4)
    normal, _ = streams.draw()
    pos, psi, r = np.zeros((n, 2)), np.zeros(n), np.zeros(n)
    op, oh, orr = np.empty((n, 2)), np.empty(n), np.empty(n)
    std = np.tile([0.01, math.radians(2.0), 0.05], (n, 1))
    noisy_pose(pos, psi, r, std, normal, op, oh, orr)
    assert op.std(axis=0) == pytest.approx([0.01, 0.01], rel=0.03)
    assert oh.std() == pytest.approx(math.radians(2.0), rel=0.03)
    assert orr.std() == pytest.approx(0.05, rel=0.03)


def test_target_reports_update_at_their_period_and_dead_reckon() -> None:
    n_env, targets, tick, period = 2, 3, 0.2, 5
    heading = np.array([[0.3, 1.0, -2.0]] * n_env)
    speed = np.array([[0.4, 0.2, 0.3]] * n_env)
    start = np.random.default_rng(0).normal(size=(n_env, targets, 2))
    countdown = np.array([[0, 2, 4]] * n_env, dtype=np.int64)  # staggered first reports
    age, report = np.zeros((n_env, targets), dtype=np.int64), np.zeros((n_env, targets, 4))
    hold, reckon = [], []
    for extrapolate, log in ((False, hold), (True, reckon)):
        cd, ag, rp = countdown.copy(), age.copy(), report.copy()
        for k in range(20):
            t = k * tick
            pos = start + t * speed[..., None] * np.stack([np.cos(heading), np.sin(heading)], -1)
            out = np.empty((n_env, targets, 4))
            target_reports(pos, heading, speed, np.full(n_env, period), cd, ag, rp,
                           np.zeros((n_env, 3)), np.full(n_env, extrapolate), tick,
                           np.zeros((n_env, 4 * targets)), out)
            log.append((pos, out))
    # held reports change only every `period` ticks, at each target's own phase
    xs = np.array([o[0, :, 0] for _, o in hold])
    changes = [np.flatnonzero(np.diff(xs[:, j]) != 0) + 1 for j in range(targets)]
    np.testing.assert_array_equal(changes[0], [5, 10, 15])
    np.testing.assert_array_equal(changes[1], [2, 7, 12, 17])
    # dead reckoning along the true course and speed is the truth
    for pos, out in reckon[4:]:
        np.testing.assert_allclose(out[..., :2], pos, atol=1e-12)


def test_target_report_noise_has_its_std() -> None:
    n_env = 20000
    streams = RandomStreams(n_env, 4, 0, numbers=4)
    normal, _ = streams.draw()
    out, report = np.empty((n_env, 1, 4)), np.zeros((n_env, 1, 4))
    target_reports(np.zeros((n_env, 1, 2)), np.zeros((n_env, 1)), np.full((n_env, 1), 0.5),
                   np.ones(n_env, dtype=np.int64), np.zeros((n_env, 1), dtype=np.int64),
                   np.zeros((n_env, 1), dtype=np.int64), report,
                   np.tile([0.02, 0.05, 0.01], (n_env, 1)), np.zeros(n_env, dtype=bool), 0.2,
                   normal, out)
    assert out[:, 0].std(axis=0) == pytest.approx([0.02, 0.02, 0.05, 0.01], rel=0.03)


def test_delay_line_delays_by_its_steps_per_environment() -> None:
    line = DelayLine(2, 1)
    line.reset(1, np.array([-2.0]), 0)
    line.reset(0, np.array([-1.0]), 3)  # grows the buffer
    out, got = np.empty((2, 1)), []
    for k in range(8):
        line(np.array([[k], [10 + k]], dtype=float), out)
        got.append(out[:, 0].copy())
    got = np.array(got)
    np.testing.assert_array_equal(got[:, 0], [-1, -1, -1, 0, 1, 2, 3, 4])
    np.testing.assert_array_equal(got[:, 1], 10 + np.arange(8))
    line.reset(1, np.array([5.0]), 6)  # growing again keeps environment 0's ring
    line(np.array([[8.0], [0.0]]), out)
    np.testing.assert_array_equal(out[:, 0], [5.0, 5.0])
    with pytest.raises(ValueError, match="delay"):
        line.reset(0, np.zeros(1), -1)


def test_sample_hold_samples_every_period() -> None:
    hold = SampleHold(2, 1, np.array([3, 1]))
    hold.reset(0)
    out, got = np.empty((2, 1)), []
    for k in range(7):
        hold(np.array([[k], [k]], dtype=float), out)
        got.append(out[:, 0].copy())
    got = np.array(got)
    np.testing.assert_array_equal(got[:, 0], [0, 0, 0, 3, 3, 3, 6])
    np.testing.assert_array_equal(got[:, 1], np.arange(7))


def test_streams_are_per_environment_and_reproducible() -> None:
    a, b = RandomStreams(3, 2, 1, numbers=12), RandomStreams(1, 2, 1, numbers=12)
    for e in range(3):
        a.seed(e, 100 + e)
    b.seed(0, 101)
    seq_a = [a.draw() for _ in range(10)]
    seq_b = [b.draw() for _ in range(10)]
    for (na, ua), (nb, ub) in zip(seq_a, seq_b, strict=True):  # env 1 of 3 = env 0 of 1
        np.testing.assert_array_equal(na[1], nb[0])
        np.testing.assert_array_equal(ua[1], ub[0])
    a.seed(0, 7)  # reseeding one environment leaves the others' streams alone
    n_next, _ = a.draw()
    np.testing.assert_array_equal(n_next[1], b.draw()[0][0])
    fresh = RandomStreams(1, 2, 1, numbers=12)
    fresh.seed(0, 7)
    np.testing.assert_array_equal(n_next[0], fresh.draw()[0][0])


def test_children_are_the_same_on_every_call() -> None:
    seq = np.random.SeedSequence(5)
    a, b = children(seq, 3), children(seq, 3)
    assert [c.generate_state(2).tolist() for c in a] == [c.generate_state(2).tolist() for c in b]
    assert len({tuple(c.generate_state(2)) for c in a}) == 3
    assert children(5, 1)[0].generate_state(2).tolist() == a[0].generate_state(2).tolist()


def test_body_loads_rotate_into_the_plan() -> None:
    body = np.array([[1.0, 0.0, 0.3], [0.0, 2.0, -0.1], [1.0, 1.0, 0.0], [0.5, 0.0, 0.0]])
    heading = np.array([math.pi / 2, 0.0, math.pi, -math.pi / 2])
    world = np.empty((4, 3))
    body_to_world(body, heading, world)
    np.testing.assert_allclose(world, [[0, 1, 0.3], [0, 2, -0.1], [-1, -1, 0], [0, -0.5, 0]],
                               atol=1e-15)
    plan = np.ones((2, 3, 6))
    add_to_plan(plan, 1, 2, body, heading)
    np.testing.assert_allclose(plan[:, 1].reshape(4, 3), 1.0 + world, atol=1e-15)
    assert np.all(plan[:, [0, 2]] == 1.0)
