"""A physical simulator of the paper's pushing experiment, written in the authors' file format.

The paper's pushing data (Sec. IV, "Dataset Collection") was never published. This module
simulates it: a Franka-like end effector (the *pusher*) under the paper's admittance controller
pushes a box along y inside a track, on five surfaces with stick-slip friction, and
:mod:`kinodyn.data.simulated_files` writes the trials like the authors' ``rostopic echo -p``
exports, so :func:`kinodyn.data.ingest.ingest` reads them unchanged. The commanded trajectories
are :mod:`kinodyn.data.trajectories`, the friction :mod:`kinodyn.data.friction`, the sensors
:mod:`kinodyn.data.sensors`; docs/pipeline.md item 22 lists every number and its source.

Units: SI throughout -- metres, seconds, kilograms, newtons. +y is the pushing direction.

Controller (the paper's, on the *measured* position and force, at each of its ticks: about
every 4.8 ms, on a 3 ms clock, its rate wandering like the real robot's, :func:`controller_ticks`;
each tick writes a row)::

    e   = p - p_d                              position error                         (m)
    f_r = Ka^-1 (Kp e - dp_d/dt)               reference force, written to f_ref.txt  (N)
    u_v = Ka (f_s - f_r) = dp_d/dt - Kp e + Ka f_s        commanded velocity          (m/s)

with ``Ka = 0.005 m/(s N)`` (the paper's) and ``Kp = 1.0 1/s``, fitted on the authors' cutting
trials (``kinodyn calibrate``: median of 42 of 43 trials, R² = 0.99996). The
controller then acts on the box like a spring ``Kp/Ka = 200 N/m`` to ``p_d`` in parallel with a
damper ``1/Ka = 200 N s/m``.

Pusher: the command reaches the robot ``command_delay_s = 0.05 s`` late and is held until the
next tick's; the end effector follows it with a first-order lag
``tau = 0.06 s`` and, on y, yields to the box's push back like a damper ``b = 400 N s/m``
(``tracking_damping``: under a steady load ``F`` it settles at ``u - F / b``)::

    d v_p/dt = (u_v(t - 0.05 s) - (0, F_c / b, 0) - v_p) / tau,  d p/dt = v_p   (3 axes)

The windowed estimator of :mod:`kinodyn.data.robot_fit` measures the delay and the lag
together as 82 ms on the default simulated files (80 ms on the real trials), and the motion
made under load as 0.81 of the commanded (0.85 real): while the box slides, the contact force
grows with its speed (the box's viscous friction below), and the end effector yields to it.

Contact pusher -> box on y: a compliant spring-damper that can only push::

    delta = p_y - y_box;   F_c = max(0, k_c delta + c_c (v_p,y - v_box)) if delta > 0 else 0

with ``k_c = 2500 N/m`` and ``c_c = 40 N s/m`` (chosen: the delayed loop's gain ``Ka k_c =
12.5 1/s`` times the 50 ms delay is 0.63 rad, inside the ``pi/2`` of a stable delay loop, and
the box on the contact spring is damped at ``zeta = c_c / (2 sqrt(k_c m))`` = 0.44 to 0.92; a
lightly damped contact rings at 9 Hz behind the delay, and the box bounces).
``y_box`` is the box face the pusher touches; the pusher starts touching it.

Box on y (mass ``m`` = 0.190 kg + added weight, normal force ``m g``, ``g = 9.81 m/s^2``), with
``phi(x)`` the trial's friction field at the box's displacement ``x``, ``mu(v)`` the Stribeck
curve (:mod:`kinodyn.data.friction`) and ``c_v = 60 N s/m`` (``viscous_friction``) the rate
dependence of a cardboard box dragged over paper, felt or cork, chosen with ``b`` so that the
motion under load is the real robot's::

    stuck:    stays at rest while F_c <= phi mu_s m g; breaks away in the step where it exceeds it
    sliding:  m d v_box/dt = F_c - phi mu(v_box) m g - c_v v_box;  sticks again (v_box = 0) in
              the step where v_box would cross zero while F_c <= phi mu_s m g

Stick-slip is not scripted: it emerges from the compliant contact, the controller's compliance
and the friction. While the box is stuck the contact holds the pusher almost still, so the
stalls -- at each phase's start, on rough patches, after each slip -- are the "motion
inhibited" blocks the labels look for; a frictionless replay of the same trial
(:func:`frictionless`) is inhibited only in its rests and ramp ends. The dataset's viscous
friction damps the slips out: its stalls are the box breaking away at a phase's start and the
rests between the phases, long and foreseeable (the pushing report's table of causes).

On x and z the pusher feels small coupling forces (the pushing point is not exactly at the
centre and the track walls rub): ``kappa_x, kappa_z ~ U(-0.03, 0.03)`` (per trial) of ``F_c``.

Sensor (a wrist force sensor's sign): ``f_s = -F_c (kappa_x, 1, kappa_z) + bias + drift +
noise``, ``p_measured = p + noise``, both per axis (:mod:`kinodyn.data.sensors`); ``f_r`` is
computed from the measured position, and the recorded rows satisfy ``u_v = Ka (f_s - f_r)`` exactly.

Integration: semi-implicit Euler (exact exponential step for the lag) at 1 kHz, the grid the
ticks lie on, vectorised over trials (each trial's rows are its own ticks). Only elementwise
IEEE arithmetic is used in the loop, so a trial's numbers do not depend on the batch around
it, bit for bit.

Surfaces (``SURFACES``): mean static/kinetic coefficients of a cardboard box on each material,
plausible literature-like values, not measured on the authors' setup (static 1.25-1.5 times
kinetic, the gap widening with roughness): crafting_paper 0.28/0.22, gouache_paper 0.38/0.28,
felt 0.45/0.32, cork 0.60/0.40, sandpaper 0.80/0.55.

Dataset (:func:`kinodyn.data.simulated_files.write_pushing_dataset`): trial ``i`` takes
combination ``c = i mod 20``, added mass ``ADDED_MASSES_G[c mod 4]``, surface
``SURFACE_NAMES[c mod 5]``, repetition ``r = i div 20``; its draws come from
``default_rng([seed, i])`` (:func:`draw_trial`).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from kinodyn.data.friction import FrictionField, draw_field, stack_fields, stribeck
from kinodyn.data.sensors import DRIFT_N_PER_S, force_noise, power_law_force_error
from kinodyn.data.trajectories import (
    CONTROL_RATE_HZ,
    DURATION_MS,
    DURATION_S,
    N_ROWS,
    PAPER_PLAN,
    SHORT_REST_PLAN,
    Phase,
    PhasePlan,
    desired_trajectory,
    draw_phases,
    draw_ticks,
    tick_events,
    uniform_ticks,
)

logger = logging.getLogger(__name__)

__all__ = ["CONTROL_RATE_HZ", "DURATION_S", "N_ROWS", "Phase", "PhasePlan", "desired_trajectory"]

GRAVITY = 9.81  # m/s^2
BOX_MASS_KG = 0.190
#: The paper's added weights (g).
ADDED_MASSES_G: tuple[int, ...] = (0, 275, 370, 645)
#: Surface name -> (mu_static, mu_kinetic), in the paper's order. Plausible values, not measured.
SURFACES: dict[str, tuple[float, float]] = {
    "cork": (0.60, 0.40),
    "sandpaper": (0.80, 0.55),
    "felt": (0.45, 0.32),
    "gouache_paper": (0.38, 0.28),
    "crafting_paper": (0.28, 0.22),
}
SURFACE_NAMES: tuple[str, ...] = tuple(SURFACES)
#: Human-readable surface names (the descriptions file's ``Surface`` column).
SURFACE_LABELS: dict[str, str] = {
    "cork": "cork",
    "sandpaper": "sandpaper",
    "felt": "felt",
    "gouache_paper": "gouache paper",
    "crafting_paper": "smooth crafting paper",
}
N_COMBINATIONS = len(ADDED_MASSES_G) * len(SURFACES)  # 20
#: A pushing phase's typical length written to the descriptions (s): 20 s / 3, rounded.
PHASE_DURATION_S = 6.5
#: Start of the end effector (m): the track lies along y in front of the robot.
START_POSITION_M: tuple[float, float, float] = (0.45, -0.20, 0.06)
START_JITTER_M = 0.005


@dataclass(frozen=True)
class PushParams:
    """Trajectory plan, controller, robot, contact, friction, sensor and integration parameters
    (SI units); per-axis values are ``(x, y, z)``.

    The defaults are the pushing dataset's, recorded in conf/config.yaml (``simulation``);
    :data:`SHORT_REST_ROBOT` is the first simulator's, which the explanation benchmark keeps."""

    plan: PhasePlan = PAPER_PLAN  #: the ranges the phases are drawn from
    ka: float = 0.005  #: compliance gain Ka, m/(s N) (the paper's)
    kp: float = 1.0  #: stiffness gain Kp, 1/s (fitted on the real trials)
    command_delay_s: float = 0.05  #: pure delay of the command, s (a multiple of 5 ms)
    velocity_lag_s: float = 0.06  #: tau of the end effector's velocity tracking, s
    #: b, N s/m: under a load F the end effector's velocity settles at ``u - F / b`` (0: stiff)
    tracking_damping: float = 400.0
    contact_stiffness: float = 2500.0  #: k_c, N/m
    contact_damping: float = 40.0  #: c_c, N s/m
    stribeck_speed: float = 0.0005  #: v_s, m/s (0: no Stribeck curve)
    viscous_friction: float = 60.0  #: c_v, N s/m: the sliding box's friction grows by c_v v
    friction_spatial: float = 0.04  #: sigma_x of the friction field along the track
    friction_repetition: float = 0.08  #: sigma_r of the factor per trial
    substeps: int = 5  #: physics steps per 5 ms (5 -> 1 kHz; a multiple of 5)
    #: the F/T noise's std within a 10-row block about its line, N, per axis
    force_noise_n: tuple[float, float, float] = (0.0119, 0.0578, 0.0119)
    #: its power spectrum's log-log slope above the corner, per axis (None: AR(1) of rho)
    force_noise_slope: tuple[float, float, float] | None = (-1.7, -1.75, -2.35)
    force_noise_corner_hz: float = 5.0  #: below it the noise's spectrum rises as f^2, Hz
    force_noise_rho: float = 0.36  #: the AR(1) noise's lag-1 autocorrelation (per 5 ms row)
    force_bias_n: float = 0.45  #: sigma of the per-trial bias, N
    force_drift_n_per_s: float = DRIFT_N_PER_S  #: sigma of the per-trial drift, N/s
    position_noise_m: tuple[float, float, float] = (0.25e-6, 0.3e-6, 0.45e-6)  #: sigma_p, m
    lateral_coupling: float = 0.03  #: kappa_x, kappa_z ~ U(-c, c)
    #: the trial's mean controller period ~ U(low, high), s, its ticks on :attr:`tick_clock_s`
    #: (:func:`kinodyn.data.trajectories.draw_ticks`); None: a tick every 5 ms
    row_period_s: tuple[float, float] | None = (0.0044, 0.0050)
    row_period_spread: float = 0.2  #: s, the log-std of the period within a trial
    row_period_time_s: float = 1.0  #: the correlation time of the period's wandering, s
    tick_clock_s: float = 0.003  #: the clock the ticks are quantised to, s (a multiple of 1 ms)
    missed_tick: float = 0.045  #: the probability that the controller misses a tick
    gravity: float = GRAVITY

    @property
    def steps_per_ms(self) -> int:
        """Physics steps per millisecond (``substeps`` per 5 ms tick, a multiple of 5)."""
        if self.substeps < 5 or self.substeps % 5:
            raise ValueError(f"substeps must be a multiple of 5, got {self.substeps}")
        return self.substeps // 5

    @property
    def delay_steps(self) -> int:
        """The command's delay in physics steps."""
        ticks = self.command_delay_s * CONTROL_RATE_HZ
        if ticks < 0 or abs(ticks - round(ticks)) > 1e-9:
            raise ValueError(f"command_delay_s must be a multiple of 5 ms >= 0, got "
                             f"{self.command_delay_s}")
        return round(ticks) * self.substeps


#: The first simulator's robot: short rests, a stiff end effector, Stribeck speed 2 mm/s, a
#: 12 % friction field and the same AR(1) force noise and white position noise on every axis.
SHORT_REST_ROBOT = PushParams(
    plan=SHORT_REST_PLAN, command_delay_s=0.04, velocity_lag_s=0.02, tracking_damping=0.0,
    stribeck_speed=0.002, viscous_friction=0.0, friction_spatial=0.12,
    force_noise_n=(0.038, 0.038, 0.038), force_noise_slope=None,
    position_noise_m=(5e-6, 5e-6, 5e-6), row_period_s=None)


def controller_ticks(rng: np.random.Generator, params: PushParams) -> np.ndarray:
    """``(R,)`` int64: the ms at which a trial's controller ticks (:func:`draw_ticks` of
    ``params.row_period_s`` and the keys after it; without it every 5 ms, no draws)."""
    if params.row_period_s is None:
        return uniform_ticks()
    return draw_ticks(rng, params.row_period_s, params.row_period_spread,
                      params.row_period_time_s, params.tick_clock_s, params.missed_tick)


@dataclass(frozen=True)
class TrialSpec:
    """One trial's setup and draws: phases, start ``(3,)``, coupling ``(2,)``, friction field
    ``(1 + 3 J,)`` (:func:`kinodyn.data.friction.draw_field`), the controller's ticks ``(R,)``
    (ms, :func:`controller_ticks`) and the noise arrays at them ``(R, 3)``."""

    mass_kg: float
    mu_static: float
    mu_kinetic: float
    phases: tuple[Phase, ...]
    start_m: tuple[float, float, float]
    coupling: tuple[float, float]
    field: np.ndarray
    ticks_ms: np.ndarray
    position_noise: np.ndarray
    force_noise: np.ndarray


def draw_trial(mass_kg: float, surface: str | tuple[float, float], seed: int | Sequence[int],
               params: PushParams = PushParams()) -> TrialSpec:
    """Draw a trial from ``default_rng(seed)``: phases, start, coupling, friction field, noise.

    ``surface`` is a name in :data:`SURFACES` or ``(mu_static, mu_kinetic)``. The draws are
    made in a fixed order whatever the arguments, so two trials with the same seed share their
    trajectory, field and noise (a frictionless replay differs in its friction only).
    """
    mu_s, mu_k = SURFACES[surface] if isinstance(surface, str) else surface
    rng = np.random.default_rng(seed)
    phases = draw_phases(rng, params.plan)
    start = np.asarray(START_POSITION_M) + rng.uniform(-START_JITTER_M, START_JITTER_M, 3)
    coupling = rng.uniform(-params.lateral_coupling, params.lateral_coupling, 2)
    field = draw_field(rng, params.friction_spatial, params.friction_repetition)
    ticks = controller_ticks(rng, params)
    position_noise = rng.normal(0.0, np.asarray(params.position_noise_m), (len(ticks), 3))
    sigma = np.asarray(params.force_noise_n)
    if params.force_noise_slope is None:  # AR(1) per row: the rows must be the 5 ms ticks
        if params.row_period_s is not None:
            raise ValueError("the AR(1) force noise needs row_period_s None (5 ms ticks)")
        forces = force_noise(rng, N_ROWS, sigma, params.force_noise_rho, params.force_bias_n,
                             params.force_drift_n_per_s, CONTROL_RATE_HZ)
    elif params.row_period_s is None:
        forces = power_law_force_error(rng, N_ROWS, sigma, np.asarray(params.force_noise_slope),
                                       params.force_noise_corner_hz, params.force_bias_n,
                                       params.force_drift_n_per_s, CONTROL_RATE_HZ)
    else:  # the sensor's noise at 1 kHz, read at the ticks
        forces = power_law_force_error(rng, DURATION_MS, sigma,
                                       np.asarray(params.force_noise_slope),
                                       params.force_noise_corner_hz, params.force_bias_n,
                                       params.force_drift_n_per_s, 1000.0, ticks)
    return TrialSpec(
        mass_kg=float(mass_kg), mu_static=float(mu_s), mu_kinetic=float(mu_k), phases=phases,
        start_m=(float(start[0]), float(start[1]), float(start[2])),
        coupling=(float(coupling[0]), float(coupling[1])), field=field, ticks_ms=ticks,
        position_noise=position_noise, force_noise=forces)


def frictionless(spec: TrialSpec) -> TrialSpec:
    """The same trial on a frictionless track (its trajectory, coupling and noise kept)."""
    return replace(spec, mu_static=0.0, mu_kinetic=0.0)


@dataclass
class _Box:
    """The boxes' state and constants, ``(N,)`` arrays."""

    mass: np.ndarray
    weight: np.ndarray  #: m g (N)
    mu_s: np.ndarray
    mu_k: np.ndarray
    field: FrictionField
    origin: np.ndarray
    y: np.ndarray
    v: np.ndarray
    stuck: np.ndarray
    static_limit: np.ndarray  #: mu_s phi m g at the box's place (N): the force that breaks it away

    def step(self, contact: np.ndarray, dt: float, stribeck_speed: float,
             viscous: float) -> None:
        """One semi-implicit Euler step of the box under the contact force ``(N,)`` (N)."""
        factor = self.field.factor(self.y - self.origin) * self.weight
        static_limit = self.mu_s * factor
        self.static_limit = static_limit
        sliding = ~self.stuck | (contact > static_limit)
        friction = stribeck(self.v, self.mu_s, self.mu_k, stribeck_speed) * factor
        if viscous > 0.0:
            friction = friction + viscous * self.v
        new_v = np.where(sliding, self.v + dt * (contact - friction) / self.mass, 0.0)
        restick = sliding & (new_v <= 0.0) & (contact <= static_limit)
        self.v = np.where(restick, 0.0, new_v)
        self.stuck = ~sliding | restick
        self.y = self.y + self.v * dt


_VECTORS = ("p", "f_s", "f_r", "p_true", "u_v")
_SCALARS = ("box", "box_velocity", "contact_force", "static_limit")


def simulate_batch(specs: Sequence[TrialSpec], p_d: np.ndarray, v_d: np.ndarray,
                   params: PushParams = PushParams()) -> dict[str, np.ndarray]:
    """Simulate N trials at once (the physics of the module docstring).

    ``p_d``, ``v_d`` ``(N, R)``: desired y position (m) and velocity (m/s) at each trial's
    ticks (``spec.ticks_ms``; R the most rows of a trial, a shorter trial's tail unread).
    Returns arrays at the controller's rows (row k = state at tick k, before that tick's command
    is computed), ``(N, R)`` with a shorter trial's tail NaN (False for ``stuck``): ``p``,
    ``f_s``, ``f_r``, ``p_true``, ``u_v`` ``(N, R, 3)`` (measured position m, sensed force N,
    reference force N, true position m, commanded velocity m/s); ``box``, ``box_velocity``,
    ``contact_force``, ``static_limit`` ``(N, R)`` (m, m/s, N, N: the force that breaks the box
    away where it is, 0 before the first step); ``stuck`` ``(N, R)``; ``rows`` ``(N,)`` int64.
    """
    n_trials = len(specs)
    rows = np.array([len(spec.ticks_ms) for spec in specs], dtype=np.int64)
    n_rows = int(rows.max())
    if any(s.mu_static < s.mu_kinetic for s in specs):
        raise ValueError("mu_static must be >= mu_kinetic")
    start = np.array([s.start_m for s in specs], dtype=np.float64)
    direction = np.ones((n_trials, 3))
    direction[:, [0, 2]] = np.array([s.coupling for s in specs])
    position_noise, sensor_noise = (np.zeros((n_trials, n_rows, 3)) for _ in range(2))
    for index, spec in enumerate(specs):
        position_noise[index, :rows[index]] = spec.position_noise
        sensor_noise[index, :rows[index]] = spec.force_noise
    mass = np.array([s.mass_kg for s in specs])
    box = _Box(mass=mass, weight=mass * params.gravity,
               mu_s=np.array([s.mu_static for s in specs]),
               mu_k=np.array([s.mu_kinetic for s in specs]),
               field=stack_fields(np.stack([s.field for s in specs])), origin=start[:, 1].copy(),
               y=start[:, 1].copy(), v=np.zeros(n_trials), stuck=np.ones(n_trials, dtype=bool),
               static_limit=np.zeros(n_trials))
    dt = 1.0 / (CONTROL_RATE_HZ * params.substeps)
    decay = math.exp(-dt / params.velocity_lag_s)
    ka, kp, k_c, c_c = params.ka, params.kp, params.contact_stiffness, params.contact_damping
    events = tick_events([spec.ticks_ms for spec in specs], params.steps_per_ms)
    delay = params.delay_steps
    # the command held since the trial's last tick, as it was at each of the last delay steps
    held, history = np.zeros((n_trials, 3)), np.zeros((delay + 1, n_trials, 3))
    counter = np.zeros(n_trials, dtype=np.int64)
    p, v_p, contact = start.copy(), np.zeros((n_trials, 3)), np.zeros(n_trials)
    out = {name: np.full((n_trials, n_rows, 3), np.nan) for name in _VECTORS}
    out.update({name: np.full((n_trials, n_rows), np.nan) for name in _SCALARS})
    out["stuck"] = np.zeros((n_trials, n_rows), dtype=bool)
    for step in range(DURATION_MS * params.steps_per_ms):
        ticking = events.get(step)
        if ticking is not None:
            row = counter[ticking]
            measured = p[ticking] + position_noise[ticking, row]
            sensed = -contact[ticking, None] * direction[ticking] + sensor_noise[ticking, row]
            target, target_v = start[ticking].copy(), np.zeros((len(ticking), 3))
            target[:, 1], target_v[:, 1] = p_d[ticking, row], v_d[ticking, row]
            reference = (kp * (measured - target) - target_v) / ka
            command = ka * (sensed - reference)
            for name, value in zip(_VECTORS, (measured, sensed, reference, p[ticking], command),
                                   strict=True):
                out[name][ticking, row] = value
            for name, value in zip(_SCALARS, (box.y, box.v, contact, box.static_limit),
                                   strict=True):
                out[name][ticking, row] = value[ticking]
            out["stuck"][ticking, row] = box.stuck[ticking]
            held[ticking] = command
            counter[ticking] += 1
        history[step % (delay + 1)] = held
        # before the first delay steps the slot read is one not yet written: zeros
        acting = history[(step - delay) % (delay + 1)]
        settling = acting
        if params.tracking_damping > 0.0:  # the load slows the end effector down
            settling = acting.copy()
            settling[:, 1] -= contact / params.tracking_damping
        v_p = settling + (v_p - settling) * decay
        p = p + v_p * dt
        compression = p[:, 1] - box.y
        contact = np.where(compression > 0.0, np.maximum(
            k_c * compression + c_c * (v_p[:, 1] - box.v), 0.0), 0.0)
        box.step(contact, dt, params.stribeck_speed, params.viscous_friction)
    out["rows"] = rows
    return out


def simulate_specs(
    specs: Sequence[TrialSpec],
    desired: tuple[np.ndarray, np.ndarray] | None = None,
    params: PushParams = PushParams(),
) -> dict[str, np.ndarray]:
    """Simulate several trials in one vectorised run; see :func:`simulate_batch` for outputs.

    ``desired`` optionally replaces every trial's drawn trajectory by one given ``(p_d, v_d)``
    pair of ``(N_ROWS,)`` arrays at the 5 ms ticks, relative to each trial's start (so
    ``p_d[0]`` should be 0); every trial must then tick every 5 ms. Adds ``time`` (s), ``p_d``
    and ``v_d`` ``(N, R)`` (NaN past a trial's rows).
    """
    starts = np.array([spec.start_m for spec in specs])
    rows = [len(spec.ticks_ms) for spec in specs]
    n_rows = max(rows)
    if desired is None:
        pairs = [desired_trajectory(spec.phases, spec.start_m[1], spec.ticks_ms)
                 for spec in specs]
    else:
        relative, velocity = (np.asarray(a, dtype=np.float64) for a in desired)
        if relative.shape != (N_ROWS,) or velocity.shape != (N_ROWS,):
            raise ValueError(f"desired p_d and v_d must be ({N_ROWS},) arrays")
        if any(not np.array_equal(spec.ticks_ms, uniform_ticks()) for spec in specs):
            raise ValueError("a desired trajectory needs trials that tick every 5 ms "
                             "(row_period_s None)")
        pairs = [(start[1] + relative, velocity) for start in starts]
    p_d, v_d, time = (np.full((len(specs), n_rows), np.nan) for _ in range(3))
    for index, (spec, (position, velocity)) in enumerate(zip(specs, pairs, strict=True)):
        p_d[index, :rows[index]], v_d[index, :rows[index]] = position, velocity
        time[index, :rows[index]] = spec.ticks_ms / 1000
    result = simulate_batch(specs, p_d, v_d, params)
    result["time"] = time
    result["p_d"] = p_d
    result["v_d"] = v_d
    return result


def simulate_trial(
    mass_kg: float,
    surface: str | tuple[float, float],
    seed: int | Sequence[int],
    *,
    desired: tuple[np.ndarray, np.ndarray] | None = None,
    params: PushParams = PushParams(),
) -> dict[str, np.ndarray]:
    """Simulate one trial; the outputs of :func:`simulate_specs` for one trial: the vectors
    ``(R, 3)``, ``rows`` an int, the rest ``(R,)``."""
    spec = draw_trial(mass_kg, surface, seed, params)
    batch = simulate_specs([spec], desired, params)
    return {name: values[0] for name, values in batch.items()}
