"""The commanded pushing trajectories of the simulator, drawn per trial.

The paper says only that a pushing trial is three phases that start and end at zero velocity,
20 s in all. Here every trial draws its own (from its generator, in this order):

- the rests: before the first phase ``U(0.05, 0.12) s``, between phases ``U(0, 0.15) s`` each,
  after the last ``U(0.05, 0.12) s`` -- short, so that a frictionless box is inhibited in about
  4 % of its blocks (its rests and ramp ends) and the labels come from the contact;
- the phase lengths: the rest of the 20 s split in proportion to three ``U(0.6, 1.4)`` weights;
- per phase a cruise speed ``V ~ U(4, 10) mm/s`` and a ramp time ``T ~ U(0.15, 0.35) s``
  (slow enough that the controller's feed-forward force ``V / Ka`` = 0.8-2 N does not break
  every box away at once: heavier boxes on rougher surfaces stall for longer).

A phase of ``D`` rows is a smooth trapezoid: the velocity rises from 0 along a raised cosine
``V (1 - cos(pi t / T)) / 2`` for ``T``, cruises at ``V`` and falls back symmetrically; its
length is ``A = V (D - T)`` and ``p_d`` is the exact integral. Phase boundaries are rows, so
``v_d`` is exactly 0 at each phase's first and last row and in the rests.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

CONTROL_RATE_HZ = 200
DURATION_S = 20.0
N_ROWS = int(DURATION_S * CONTROL_RATE_HZ)  # 4000
N_PHASES = 3
EDGE_REST_S: tuple[float, float] = (0.05, 0.12)
PAUSE_S: tuple[float, float] = (0.0, 0.15)
WEIGHT_RANGE: tuple[float, float] = (0.6, 1.4)
SPEED_RANGE_M_S: tuple[float, float] = (0.004, 0.010)
RAMP_RANGE_S: tuple[float, float] = (0.15, 0.35)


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


def draw_phases(rng: np.random.Generator) -> tuple[Phase, ...]:
    """Draw one trial's three phases (module docstring), in a fixed order of draws."""
    rests = np.concatenate([[rng.uniform(*EDGE_REST_S)], rng.uniform(*PAUSE_S, N_PHASES - 1),
                            [rng.uniform(*EDGE_REST_S)]])
    weights = rng.uniform(*WEIGHT_RANGE, N_PHASES)
    speeds = rng.uniform(*SPEED_RANGE_M_S, N_PHASES)
    ramps = rng.uniform(*RAMP_RANGE_S, N_PHASES)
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


def desired_trajectory(phases: Sequence[Phase],
                       start_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``p_d`` and ``dp_d/dt`` of the phases at the controller's rows: each ``(N_ROWS,)``
    float64 (m, m/s), row ``k`` at time ``k / 200 s``."""
    rows = np.arange(N_ROWS)
    p_d = np.full(N_ROWS, float(start_m))
    v_d = np.zeros(N_ROWS)
    offset = float(start_m)
    for phase in phases:
        if phase.last - phase.first < 2 * phase.ramp_s * CONTROL_RATE_HZ:
            raise ValueError(f"phase rows {phase.first}..{phase.last} shorter than its ramps")
        inside = rows[phase.first:phase.last + 1]
        since = (inside - phase.first) / CONTROL_RATE_HZ
        until = (phase.last - inside) / CONTROL_RATE_HZ
        edge = np.minimum(since, until)
        in_ramp = edge < phase.ramp_s
        speed = np.full(inside.shape, phase.speed)
        speed[in_ramp] = phase.speed / 2 * (1 - np.cos(np.pi * edge[in_ramp] / phase.ramp_s))
        moved = phase.speed * (since - phase.ramp_s / 2)
        rising, falling = in_ramp & (since < until), in_ramp & (since >= until)
        moved[rising] = _ramp_length(phase.speed, phase.ramp_s, since[rising])
        moved[falling] = phase.length_m - _ramp_length(phase.speed, phase.ramp_s, until[falling])
        p_d[phase.first:phase.last + 1] = offset + moved
        v_d[phase.first:phase.last + 1] = speed
        offset += phase.length_m
        p_d[phase.last + 1:] = offset
    return p_d, v_d
