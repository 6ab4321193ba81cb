"""The sensing stage: what the policy observes of the world, and when its rudder acts.

One :class:`Sensing` serves ``nsim`` simulations (the own ship of each), once per
decision, in this order: :meth:`Sensing.step` draws the decision's random numbers, then
the ``observe_*`` methods turn true values into measured ones and
:meth:`Sensing.rudder` delays the rudder command. Per simulation, from its
:class:`~smass_mj.sea.params.SensorNoiseParams` and
:class:`~smass_mj.sea.params.ActuatorParams`:

- rangefinder: the true scan sampled every ``scan_period``, with noise, dropouts and false
  returns (:func:`~smass_mj.sea.sensors.noisy_ranges`), delivered ``scan_delay`` later
  (:mod:`smass_mj.sea.delay`);
- own pose: white noise on position, heading and yaw rate;
- target ships: AIS-like reports every ``target_update_period``, staggered per target;
- rudder: the command reaches the steering gear ``rudder_delay`` later.

Periods and delays are whole decisions (rounded to the nearest). Each simulation draws
the same count of numbers per decision (pose and target reports) and per scan (the
rangefinder's) whatever is switched on, so its noise depends only on its seed, its
decision count and its scan rate.
"""

from __future__ import annotations

import numpy as np

from smass_mj.sea.delay import DelayLine, SampleHold
from smass_mj.sea.params import ActuatorParams, SensorNoiseParams, steps_of
from smass_mj.sea.sensors import noisy_pose, noisy_ranges, target_reports
from smass_mj.sea.streams import RandomStreams, children


class Sensing:
    """Sensor noise, update rates and delays of ``nsim`` own ships."""

    def __init__(self, nsim: int, beams: int, max_range: float, targets: int,
                 decision: float) -> None:
        self.beams, self.max_range, self.targets, self.decision = beams, max_range, targets, \
            decision
        self.streams = RandomStreams(nsim, 4 + 4 * targets, 0)  # pose and reports
        self.scan_streams = RandomStreams(nsim, beams, beams)  # one row per scan
        self.range_noise = np.zeros((nsim, 4))
        self.pose_std = np.zeros((nsim, 3))
        self.target_std = np.zeros((nsim, 3))
        self.extrapolate = np.zeros(nsim, dtype=bool)
        self.target_period = np.ones(nsim, dtype=np.int64)
        self.countdown = np.zeros((nsim, targets), dtype=np.int64)
        self.age = np.zeros((nsim, targets), dtype=np.int64)
        self.report = np.zeros((nsim, targets, 4))
        self.stagger = np.ones((nsim, targets), dtype=np.int64)  # ticks to the 2nd report
        self.fresh = np.zeros(nsim, dtype=bool)  # reset, no report yet
        self.scan_hold = SampleHold(nsim, beams)
        self.scan_delay = DelayLine(nsim, beams)
        self.rudder_delay = DelayLine(nsim, 1)
        self._noisy = np.zeros((nsim, beams))
        self._held = np.zeros((nsim, beams))
        self._ranges = np.zeros((nsim, beams))
        self._pose = (np.zeros((nsim, 2)), np.zeros(nsim), np.zeros(nsim))
        self._targets = np.zeros((nsim, targets, 4))
        self._rudder = np.zeros((nsim, 1))
        self._normal = np.zeros((nsim, 4 + 4 * targets))  # this decision's draws
        self._last: list[tuple[SensorNoiseParams, ActuatorParams] | None] = [None] * nsim
        self._scan_steps = np.ones(nsim, dtype=np.int64)  # decisions per scan
        self._scan_delay_steps = np.zeros(nsim, dtype=np.int64)
        self._rudder_delay_steps = np.zeros(nsim, dtype=np.int64)

    def reset(self, env: int, sensors: SensorNoiseParams, actuators: ActuatorParams,
              seed: int | np.random.SeedSequence | np.random.Generator, ranges: np.ndarray,
              rudder: float = 0.0) -> None:
        """Simulation ``env`` gets these sensors, its scan buffers filled with the true
        ``ranges`` (B,) and its rudder line with ``rudder``. Its targets report on their
        first decision, then at staggered times. A seed gives the stagger and the stream
        each a child of it; a Generator draws the stagger and goes on as the stream."""
        if isinstance(seed, np.random.Generator):
            stagger_rng = stream_rng = seed
        else:
            stream_seed, stagger_seed = children(seed, 2)
            stream_rng, stagger_rng = (np.random.default_rng(stream_seed),
                                       np.random.default_rng(stagger_seed))
        self.configure(env, sensors, actuators)
        self.seed(env, stream_rng)
        self.restart(np.array([env]), [stagger_rng], ranges[None], np.array([rudder]))

    def configure(self, env: int, sensors: SensorNoiseParams, actuators: ActuatorParams
                  ) -> None:
        """Simulation ``env``'s noise parameters, periods and delays (in decisions); kept
        as they are when these are the objects it was configured with."""
        last = self._last[env]
        if last is not None and last[0] is sensors and last[1] is actuators:
            return
        s = sensors
        self.range_noise[env] = s.range_noise, s.range_noise_floor, s.dropout, s.false_return
        self.pose_std[env] = s.position_noise, s.heading_noise, s.yaw_rate_noise
        self.target_std[env] = s.target_position_noise, s.target_heading_noise, \
            s.target_speed_noise
        self.extrapolate[env] = s.target_extrapolate
        self.target_period[env] = max(steps_of(s.target_update_period, self.decision), 1)
        self._scan_steps[env] = max(steps_of(s.scan_period, self.decision), 1)
        self._scan_delay_steps[env] = steps_of(s.scan_delay, self.decision)
        self._rudder_delay_steps[env] = steps_of(actuators.rudder_delay, self.decision)
        self._last[env] = (sensors, actuators)

    def restart(self, ids: np.ndarray, rngs: list[np.random.Generator], ranges: np.ndarray,
                rudder: np.ndarray) -> None:
        """New episodes of configured simulations ``ids``: their targets' stagger drawn
        from ``rngs`` (one each), the scan buffers full of the true ``ranges`` (n, B), the
        rudder lines of ``rudder`` (n,) rad; their first decision is a scan and a report
        of every target."""
        if self.targets:
            for i, rng in zip(ids.tolist(), rngs, strict=True):
                self.stagger[i] = rng.integers(1, self.target_period[i] + 1, self.targets)
        self.countdown[ids] = 0
        self.age[ids] = 0
        self.fresh[ids] = True
        self.scan_hold.restart(ids, self._scan_steps[ids])
        self.scan_delay.restart(ids, ranges, self._scan_delay_steps[ids])
        self.rudder_delay.restart(ids, rudder[:, None], self._rudder_delay_steps[ids])

    def seed(self, env: int, seed: int | np.random.SeedSequence | np.random.Generator
             ) -> None:
        """Simulation ``env``'s streams draw from ``seed`` (both from one Generator, which
        they continue, or each from its own child of a seed)."""
        if isinstance(seed, np.random.Generator):
            self.streams.seed(env, seed)
            self.scan_streams.seed(env, seed)
        else:
            pose, scan = children(seed, 2)
            self.streams.seed(env, pose)
            self.scan_streams.seed(env, scan)

    def step(self) -> None:
        """Draw this decision's random numbers of the pose and the reports (call once
        per decision, first)."""
        self._normal = self.streams.draw()[0]

    def observe_ranges(self, ranges: np.ndarray, out: np.ndarray | None = None
                       ) -> np.ndarray:
        """Measured scans (nsim, B) from true ``ranges`` (nsim, B) (u), into ``out`` if
        given (else a buffer the next call overwrites)."""
        normal, uniform = self.scan_streams.draw(self.scan_hold.due())  # scans only
        noisy_ranges(ranges, self.max_range, self.range_noise, normal, uniform, self._noisy)
        self.scan_hold(self._noisy, self._held)
        out = self._ranges if out is None else out
        self.scan_delay(self._held, out)
        return out

    def observe_pose(self, position: np.ndarray, heading: np.ndarray, yaw_rate: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Measured (position (nsim, 2), heading (nsim,), yaw rate (nsim,))."""
        noisy_pose(position, heading, yaw_rate, self.pose_std, self._normal[:, :4], *self._pose)
        return self._pose

    def observe_targets(self, position: np.ndarray, heading: np.ndarray, speed: np.ndarray
                        ) -> np.ndarray:
        """Reported targets (nsim, T, 4): x, y (u), heading (rad), speed (u/s), from the
        true ``position`` (nsim, T, 2), ``heading`` (nsim, T), ``speed`` (nsim, T)."""
        target_reports(position, heading, speed, self.target_period, self.countdown,
                       self.age, self.report, self.target_std, self.extrapolate,
                       self.decision, self._normal[:, 4:], self._targets)
        if self.fresh.any():  # after a reset's first report, each target keeps its phase
            self.countdown[self.fresh] = self.stagger[self.fresh] - 1
            self.fresh[:] = False
        return self._targets

    def rudder(self, command: np.ndarray) -> np.ndarray:
        """The rudder command (nsim,) rad that reaches the steering gear now."""
        self.rudder_delay(command[:, None], self._rudder)
        return self._rudder[:, 0]
