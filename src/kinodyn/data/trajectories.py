"""The commanded pushing trajectories of the simulator, drawn per trial.

The paper says only that a pushing trial is three phases that start and end at zero velocity,
20 s in all. Here every trial draws its own from a :class:`PhasePlan` (from its generator, in
this order):

- the rests: before the first phase and after the last ``U(edge_rest_s)`` each, between phases
  ``U(pause_s)`` each;
- the phase lengths: the rest of the 20 s split in proportion to three ``U(weight_range)``
  weights;
- per phase a cruise speed ``V ~ U(speed_range_m_s)`` and a ramp time ``T ~ U(ramp_range_s)``.

:data:`PAPER_PLAN` is the pushing dataset's: rests of 0.5-1 s at the ends and pauses of 1.5-3 s
between the phases, like an operator's pushes with a stop between them, so that the long,
foreseeable stops the paper's labels find come from the phase ends and the break-away after
them; speeds of 4-10 mm/s (the controller's feed-forward force ``V / Ka`` = 0.8-2 N does not
break every box away at once: heavier boxes on rougher surfaces stall for longer).
:data:`SHORT_REST_PLAN` has rests of 0.05-0.12 s and pauses of 0-0.15 s (a frictionless box is
inhibited in about 4 % of its blocks); the explanation benchmark keeps it
(:mod:`kinodyn.explain.groundtruth_tasks`).

A phase of ``D`` rows is a smooth trapezoid: the velocity rises from 0 along a raised cosine
``V (1 - cos(pi t / T)) / 2`` for ``T``, cruises at ``V`` and falls back symmetrically; its
length is ``A = V (D - T)`` and ``p_d`` is the exact integral. Phase boundaries are rows, so
``v_d`` is exactly 0 at each phase's first and last row and in the rests.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

CONTROL_RATE_HZ = 200
DURATION_S = 20.0
N_ROWS = int(DURATION_S * CONTROL_RATE_HZ)  # 4000
N_PHASES = 3
#: The trial's length in milliseconds, the grid the controller's ticks lie on.
DURATION_MS = round(DURATION_S * 1000)
#: The controller's longest period, in ticks of its clock (6.6 ms on the 3 ms clock).
LONGEST_PERIOD_TICKS = 2.2


@dataclass(frozen=True)
class PhasePlan:
    """The ranges a trial's phases are drawn from, each ``(low, high)`` of a uniform draw."""

    edge_rest_s: tuple[float, float]  #: rest before the first and after the last phase (s)
    pause_s: tuple[float, float]  #: rest between two phases (s)
    weight_range: tuple[float, float]  #: a phase's share of the moving time, before normalising
    speed_range_m_s: tuple[float, float]  #: cruise speed V (m/s)
    ramp_range_s: tuple[float, float]  #: ramp time T (s)


#: The pushing dataset's plan (module docstring).
PAPER_PLAN = PhasePlan(edge_rest_s=(0.5, 1.0), pause_s=(1.5, 3.0), weight_range=(0.6, 1.4),
                       speed_range_m_s=(0.004, 0.010), ramp_range_s=(0.15, 0.35))
#: Short rests and pauses (module docstring).
SHORT_REST_PLAN = PhasePlan(edge_rest_s=(0.05, 0.12), pause_s=(0.0, 0.15),
                            weight_range=(0.6, 1.4), speed_range_m_s=(0.004, 0.010),
                            ramp_range_s=(0.15, 0.35))


@dataclass(frozen=True)
class Phase:
    """One pushing phase: rows ``first`` .. ``last`` (velocity 0 at both), cruise speed (m/s),
    ramp time (s)."""

    first: int
    last: int
    speed: float
    ramp_s: float

    @property
    def length_m(self) -> float:
        """``A = V (D - T)`` (m), D the phase's duration."""
        return self.speed * ((self.last - self.first) / CONTROL_RATE_HZ - self.ramp_s)


def draw_phases(rng: np.random.Generator, plan: PhasePlan = PAPER_PLAN) -> tuple[Phase, ...]:
    """Draw one trial's three phases from ``plan`` (module docstring), in a fixed order of
    draws whatever the plan."""
    rests = np.concatenate([[rng.uniform(*plan.edge_rest_s)],
                            rng.uniform(*plan.pause_s, N_PHASES - 1),
                            [rng.uniform(*plan.edge_rest_s)]])
    weights = rng.uniform(*plan.weight_range, N_PHASES)
    speeds = rng.uniform(*plan.speed_range_m_s, N_PHASES)
    ramps = rng.uniform(*plan.ramp_range_s, N_PHASES)
    moving_s = (N_ROWS - 1) / CONTROL_RATE_HZ - rests.sum()
    durations = moving_s * weights / weights.sum()
    phases, time_s = [], 0.0
    for index in range(N_PHASES):
        time_s += rests[index]
        first = round(time_s * CONTROL_RATE_HZ)
        time_s += durations[index]
        last = round(time_s * CONTROL_RATE_HZ)
        phases.append(Phase(first=first, last=last, speed=float(speeds[index]),
                            ramp_s=float(ramps[index])))
    return tuple(phases)


def _ramp_length(speed: float, ramp_s: float, t: np.ndarray) -> np.ndarray:
    """Distance covered ``t`` s into a raised-cosine ramp up (m)."""
    return speed / 2 * (t - ramp_s / np.pi * np.sin(np.pi * t / ramp_s))


def uniform_ticks() -> np.ndarray:
    """``(N_ROWS,)`` int64: the controller's ticks every 5 ms over the trial (ms from its start)."""
    return np.arange(N_ROWS, dtype=np.int64) * (1000 // CONTROL_RATE_HZ)


def draw_ticks(rng: np.random.Generator, period_s: tuple[float, float], spread: float,
               memory_s: float, clock_s: float, missed: float) -> np.ndarray:
    """``(R,)`` int64: the ms (from the trial's start, the first 0) at which the controller
    ticks and a row is written.

    The real trials' rows lie on a 3 ms clock, one to four of its ticks apart, and their rate
    wanders within a trial (one trial runs at 6 ms, then at 3.3 ms): per trial the mean spacing
    is 4.63 / 4.76 / 4.98 ms (25 / 50 / 75 % over the 43 described trials), a 10-row block
    lasts its trial's mean within a coefficient of variation of 0.20, 47.5 % of the spacings
    are one clock tick and 4.6 % exceed 7.5 ms (``kinodyn calibrate``). So the controller's
    period is ``T_n = T exp(s x_n - s^2 / 2)`` (at least one clock tick of ``clock_s``, at
    most :data:`LONGEST_PERIOD_TICKS` of them), ``T ~ U(period_s)`` the trial's, ``s =
    spread`` and ``x`` an AR(1) of unit variance whose correlation time is ``memory_s``; its
    nominal ticks start at ``u T``, ``u ~ U(0, 1)``, each one waits for the clock's next tick,
    and a nominal tick is missed with probability ``missed``. Draws, in order: ``T``, ``u``,
    the AR(1)'s innovations and the misses (one per possible tick)."""
    clock_ms = clock_s * 1000
    mean_ms = rng.uniform(*period_s) * 1000
    start = rng.uniform() * mean_ms
    possible = math.floor(DURATION_MS / clock_ms) + 2
    innovations = rng.standard_normal(possible)
    skipped = rng.uniform(size=possible) < missed
    memory_ms = memory_s * 1000
    nominal, time_ms, state = [], start, float(innovations[0])
    for index in range(possible):
        if time_ms >= DURATION_MS + clock_ms:
            break
        if not skipped[index]:
            nominal.append(time_ms)
        period = min(max(mean_ms * math.exp(spread * state - spread * spread / 2), clock_ms),
                     LONGEST_PERIOD_TICKS * clock_ms)
        decay = math.exp(-period / memory_ms)
        state = decay * state + math.sqrt(1.0 - decay * decay) * float(innovations[index])
        time_ms += period
    ticks = np.unique(np.ceil(np.array(nominal) / clock_ms).astype(np.int64)) * round(clock_ms)
    ticks = ticks - ticks[0]
    return ticks[ticks < DURATION_MS]


def tick_events(ticks_ms: Sequence[np.ndarray], steps_per_ms: int) -> dict[int, np.ndarray]:
    """Physics step (``steps_per_ms`` a millisecond) -> ``(K,)`` the trials whose controller
    ticks at it, of each trial's ticks ``ticks_ms[i]`` ``(R_i,)`` (ms)."""
    steps = np.concatenate([ticks * steps_per_ms for ticks in ticks_ms])
    trials = np.concatenate([np.full(len(ticks), i) for i, ticks in enumerate(ticks_ms)])
    order = np.lexsort((trials, steps))
    steps, trials = steps[order], trials[order]
    edges = np.flatnonzero(np.diff(steps)) + 1
    return {int(group_steps[0]): group_trials for group_steps, group_trials in
            zip(np.split(steps, edges), np.split(trials, edges), strict=True)}


def desired_trajectory(phases: Sequence[Phase], start_m: float = 0.0,
                       ticks_ms: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``p_d`` and ``dp_d/dt`` of the phases at the controller's ticks ``ticks_ms`` ``(R,)``
    (ms from the trial's start; None: :func:`uniform_ticks`, row ``k`` at ``k / 200 s``): each
    ``(R,)`` float64 (m, m/s). A phase's rows are the ticks from its first plan tick's time to
    its last's, inclusive (plan tick ``j`` lies at ``5 j`` ms)."""
    ticks = uniform_ticks() if ticks_ms is None else np.asarray(ticks_ms, dtype=np.int64)
    step_ms = 1000 // CONTROL_RATE_HZ
    p_d = np.full(ticks.shape, float(start_m))
    v_d = np.zeros(ticks.shape)
    offset = float(start_m)
    for phase in phases:
        if phase.last - phase.first < 2 * phase.ramp_s * CONTROL_RATE_HZ:
            raise ValueError(f"phase rows {phase.first}..{phase.last} shorter than its ramps")
        first_ms, last_ms = phase.first * step_ms, phase.last * step_ms
        inside = (ticks >= first_ms) & (ticks <= last_ms)
        # whole milliseconds over 1000: on the 5 ms ticks exactly (k - first) / 200
        since = (ticks[inside] - first_ms) / 1000
        until = (last_ms - ticks[inside]) / 1000
        edge = np.minimum(since, until)
        in_ramp = edge < phase.ramp_s
        speed = np.full(since.shape, phase.speed)
        speed[in_ramp] = phase.speed / 2 * (1 - np.cos(np.pi * edge[in_ramp] / phase.ramp_s))
        moved = phase.speed * (since - phase.ramp_s / 2)
        rising, falling = in_ramp & (since < until), in_ramp & (since >= until)
        moved[rising] = _ramp_length(phase.speed, phase.ramp_s, since[rising])
        moved[falling] = phase.length_m - _ramp_length(phase.speed, phase.ramp_s, until[falling])
        p_d[inside] = offset + moved
        v_d[inside] = speed
        offset += phase.length_m
        p_d[ticks > last_ms] = offset
    return p_d, v_d
