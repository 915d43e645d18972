"""A physical simulator of the paper's pushing experiment, written in the authors' file format.

The paper's pushing data (Sec. IV, "Dataset Collection") was never published. This module
simulates it: a Franka-like end effector (the *pusher*) under the paper's admittance controller
pushes a box along y inside a track, on five surfaces with Coulomb stick-slip friction, and the
trials are written exactly like the authors' ``rostopic echo -p`` exports, so
:func:`kinodyn.data.ingest.ingest` reads them unchanged.

Units: SI throughout -- metres, seconds, kilograms, newtons; timestamps in the files are integer
nanoseconds. Sign convention: +y is the pushing direction.

Model (all arrays are per trial; one trial is a row of the vectorised state)
------------------------------------------------------------------------------
Controller (the paper's, running at 200 Hz on the *measured* position and force)::

    e   = p - p_d                              position error                         (m)
    f_r = Ka^-1 (Kp e - dp_d/dt)               reference force, written to f_ref.txt  (N)
    u_v = Ka (f_s - f_r)                       commanded velocity                     (m/s)
        = dp_d/dt - Kp e + Ka f_s

with scalar gains on all three axes: ``Ka = 0.005 m/(s N)`` (the paper's), ``Kp = 2 1/s``
(chosen; the controller then acts on the box like a spring ``Kp/Ka = 400 N/m`` to ``p_d`` in
parallel with a damper ``1/Ka = 200 N s/m``). ``u_v`` is held between controller ticks.

Pusher (end effector), first-order velocity lag ``tau = 0.02 s``::

    d v_p/dt = (u_v - v_p) / tau,     d p/dt = v_p                  (3 axes)

Contact pusher -> box on y: a compliant spring-damper that can only push::

    delta = p_y - y_box                          compression (m); contact when delta > 0
    F_c   = max(0, k_c delta + c_c (v_p,y - v_box))  if delta > 0 else 0     (N, F_c >= 0)

with ``k_c = 5000 N/m`` and ``c_c = 4 N s/m``; the pusher starts touching the box
(``delta = 0``). ``y_box`` is the coordinate of the box face the pusher touches.

Box on y (mass ``m`` = 0.190 kg + added weight, normal force ``m g`` with ``g = 9.81 m/s^2``),
Coulomb friction with static and kinetic coefficients ``mu_s > mu_k``::

    stuck:    stays at rest (v_box = 0, y_box unchanged) while F_c <= mu_s m g;
              breaks away (becomes sliding) in the step where F_c > mu_s m g.
    sliding:  m d v_box/dt = F_c - mu_k m g        (the box only moves along +y: F_c >= 0)
              sticks again (v_box = 0) in the step where v_box would cross zero while
              F_c <= mu_s m g.

Stick-slip is not scripted: it emerges from the compliant contact, the controller's compliance
and ``mu_s > mu_k``. With ``mu_s == mu_k`` a steady push slides smoothly once it has broken
away. While the box is stuck the stiff contact holds the pusher almost still (force builds at
about ``Kp/Ka * v_d``), so with a slow cruise a heavy box on a rough surface stalls for tenths of
a second between slips -- the "motion inhibited" blocks the paper's labels look for.

The track constrains the box to y. On x and z the pusher feels only small coupling forces (the
pushing point is not exactly at the centre and the track walls rub): a fraction
``kappa_x, kappa_z ~ U(-0.03, 0.03)`` (per trial) of ``F_c``. Those forces enter the controller
like any other, so p_x and p_z drift by at most about ``Ka kappa F_c / Kp`` (< 0.5 mm).

Sensor (sign convention of a wrist force sensor): the sensed force is the force the box exerts
on the end effector, which resists the push::

    f_s = -F_c (kappa_x, 1, kappa_z) + N(0, sigma_f^2 I),   sigma_f = 0.03 N
    p_measured = p + N(0, sigma_p^2 I),                      sigma_p = 5e-6 m

so pushing the box along +y measures ``f_s,y < 0``, and ``u_v = ... + Ka f_s`` slows the pusher
down when it meets resistance (the admittance behaviour). ``f_r`` is computed from the measured
position; the recorded rows satisfy ``u_v = Ka (f_s - f_r)`` exactly.

Integration: semi-implicit Euler (exact exponential step for the lag) at 1 kHz -- five physics
steps per 200 Hz controller tick -- vectorised over trials (one loop over time, arrays over
trials). Only elementwise IEEE arithmetic is used inside the loop, so a trial's numbers do not
depend on which other trials share the batch, and every run is bit-for-bit deterministic.

Desired trajectory ``p_d(t)`` (y only; x and z hold their start): 20 s at 200 Hz (4000 rows),
three pushing phases of 5 s, each starting and ending at zero velocity, separated by rests:
rest 1 s, push, rest 1.5 s, push, rest 1.5 s, push, rest 1 s. A phase of length ``A_i``
(drawn ``U(0.02, 0.045) m`` per trial) is a smooth trapezoid: the velocity rises from 0 along
a raised cosine ``V_i (1 - cos(pi t' / 0.75 s)) / 2`` for 0.75 s, cruises at
``V_i = A_i / 4.25 s`` (4.7 to 10.6 mm/s), and falls back to 0 symmetrically; ``p_d`` is the
exact integral. The slow cruise lets heavy boxes on rough surfaces stall (stick) for many
blocks, and the rests give every trial inhibited blocks.

Surfaces (``SURFACES``): static/kinetic friction coefficients of a cardboard box on each
material, chosen as plausible literature-like values, not measured on the authors' setup
(paper on paper 0.2-0.4, felt/textile 0.3-0.5, cork 0.4-0.6, sandpaper 0.6-0.9; static
1.25-1.5 times kinetic, the gap widening with roughness)::

    crafting_paper (smooth crafting paper)  mu_s 0.28  mu_k 0.22
    gouache_paper                           mu_s 0.38  mu_k 0.28
    felt                                    mu_s 0.45  mu_k 0.32
    cork                                    mu_s 0.60  mu_k 0.40
    sandpaper                               mu_s 0.80  mu_k 0.55

Dataset (:func:`kinodyn.data.simulated_files.write_pushing_dataset`): 48 trials, like the paper.
Trial ``i`` (0-based) takes combination ``c = i mod 20`` with added mass
``ADDED_MASSES_G[c mod 4]`` and surface ``SURFACE_NAMES[c mod 5]`` (4 and 5 are coprime, so
``c = 0..19`` is every combination once), repetition ``r = i div 20``; its physics uses the
generator ``default_rng([seed, i])`` (new amplitudes and noise for every repetition). With 48
trials each mass has 12 trials and each surface 9 or 10. The trial id is ``<day>/<trial>``: day
``dd_mm`` = 5 October 2020 plus ``r`` days, trial ``c + 1`` as two digits (``05_10/01`` ..
``07_10/08``).

Splits (folders): ``train``/``test`` is a random 75/25 split by trial (``round(n/4)`` test
trials from ``default_rng([seed, n_trials, 1]).permutation``); ``generalization_train``/
``generalization_test`` hold one surface out (``held_out``, default ``felt``, the middle of
the roughness range). ``pushing_descriptions.csv`` keeps the cutting columns that
:func:`kinodyn.data.descriptions.read_descriptions` requires (Ka; Duration (s) = one pushing
phase, 5; sawing range, repetitions, z step = 0; Object = the surface name, so
leave-one-object-out is leave-one-surface-out) and adds Surface, Added mass (g) and Mass (g).
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

logger = logging.getLogger(__name__)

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

CONTROL_RATE_HZ = 200
DURATION_S = 20.0
N_ROWS = int(DURATION_S * CONTROL_RATE_HZ)  # 4000
PHASE_DURATION_S = 5.0
#: Length of the velocity ramps at both ends of a phase (s).
RAMP_S = 0.75
#: Rests before the first phase, between phases and after the last (s); with three 5 s
#: phases they add up to 20 s.
RESTS_S: tuple[float, ...] = (1.0, 1.5, 1.5, 1.0)
AMPLITUDE_RANGE_M: tuple[float, float] = (0.02, 0.045)
#: Start of the end effector (m): the track lies along y in front of the robot.
START_POSITION_M: tuple[float, float, float] = (0.45, -0.20, 0.06)
START_JITTER_M = 0.005


@dataclass(frozen=True)
class PushParams:
    """Controller, contact, sensor and integration parameters (SI units)."""

    ka: float = 0.005  #: compliance gain Ka, m/(s N) (the paper's)
    kp: float = 2.0  #: stiffness gain Kp, 1/s (chosen)
    contact_stiffness: float = 5000.0  #: k_c, N/m
    contact_damping: float = 4.0  #: c_c, N s/m
    velocity_lag_s: float = 0.02  #: tau of the end effector's velocity tracking, s
    substeps: int = 5  #: physics steps per controller tick (5 -> 1 kHz)
    force_noise_n: float = 0.03  #: sigma_f, N (all axes)
    position_noise_m: float = 5e-6  #: sigma_p, m (all axes)
    lateral_coupling: float = 0.03  #: kappa_x, kappa_z ~ U(-c, c)
    gravity: float = GRAVITY


def phase_bounds() -> list[tuple[int, int]]:
    """Rows ``(start, end)`` of the three pushing phases (velocity 0 at both rows)."""
    bounds: list[tuple[int, int]] = []
    time_s = 0.0
    for rest in RESTS_S[:-1]:
        time_s += rest
        start = round(time_s * CONTROL_RATE_HZ)
        time_s += PHASE_DURATION_S
        bounds.append((start, round(time_s * CONTROL_RATE_HZ)))
    return bounds


def desired_trajectory(
    amplitudes_m: Sequence[float], start_m: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Desired y position and velocity of the three-phase push at the controller's rows.

    ``amplitudes_m`` holds the three phase lengths A_i (m). Each phase is a smooth trapezoid:
    raised-cosine velocity ramps of ``RAMP_S`` up from and down to rest around a cruise at
    ``V_i = A_i / (PHASE_DURATION_S - RAMP_S)``. Returns ``p_d`` and ``dp_d/dt``, each
    ``(N_ROWS,)`` float64 (m, m/s); row ``k`` is time ``k / 200 s``. Outside the phases the
    velocity is exactly 0, and so it is at each phase's first and last row.
    """
    amplitudes = [float(a) for a in amplitudes_m]
    if len(amplitudes) != len(RESTS_S) - 1:
        raise ValueError(f"need {len(RESTS_S) - 1} amplitudes, got {len(amplitudes)}")
    rows = np.arange(N_ROWS)
    p_d = np.full(N_ROWS, float(start_m))
    v_d = np.zeros(N_ROWS)
    offset = float(start_m)
    ramp_rows = round(RAMP_S * CONTROL_RATE_HZ)
    for (first, last), amplitude in zip(phase_bounds(), amplitudes, strict=True):
        cruise = amplitude / (PHASE_DURATION_S - RAMP_S)
        inside = rows[first : last + 1]
        since, until = inside - first, last - inside  # rows since the start, until the end
        edge = np.minimum(since, until)  # rows from the nearer end of the phase
        in_ramp = edge < ramp_rows
        angle = np.pi * edge[in_ramp] / ramp_rows
        speed = np.full(inside.shape, cruise)
        speed[in_ramp] = cruise / 2 * (1 - np.cos(angle))
        ramp_time = edge[in_ramp] / CONTROL_RATE_HZ
        ramp_length = cruise / 2 * (ramp_time - RAMP_S / np.pi * np.sin(angle))
        moved = cruise * (since / CONTROL_RATE_HZ - RAMP_S / 2)
        moved[in_ramp & (since < until)] = ramp_length[(since < until)[in_ramp]]
        moved[in_ramp & (since >= until)] = amplitude - ramp_length[(since >= until)[in_ramp]]
        p_d[first : last + 1] = offset + moved
        v_d[first : last + 1] = speed
        offset += amplitude
        p_d[last + 1 :] = offset
    return p_d, v_d


# One function, on purpose: the integration loop reads its random draws in a fixed order; the
# committed simulated datasets (and every report from them) depend on that order.
def simulate_batch(
    mass_kg: np.ndarray,
    mu_static: np.ndarray,
    mu_kinetic: np.ndarray,
    start_m: np.ndarray,
    p_d: np.ndarray,
    v_d: np.ndarray,
    position_noise: np.ndarray,
    force_noise: np.ndarray,
    coupling: np.ndarray,
    params: PushParams = PushParams(),
) -> dict[str, np.ndarray]:
    """Simulate N trials at once (the physics of the module docstring).

    Inputs (N trials, R rows at 200 Hz): ``mass_kg``, ``mu_static``, ``mu_kinetic`` ``(N,)``;
    ``start_m`` ``(N, 3)`` end-effector start (the box face touches it); ``p_d``, ``v_d``
    ``(N, R)`` desired y position (m) and velocity (m/s); ``position_noise``, ``force_noise``
    ``(N, R, 3)`` sensor noise already scaled (m, N); ``coupling`` ``(N, 2)`` kappa_x, kappa_z.

    Returns arrays sampled at the controller's rows (row k = state at time k / 200 s, before
    that tick's command acts): ``p``, ``f_s``, ``f_r`` ``(N, R, 3)`` the measured position (m),
    sensed force (N) and reference force (N); ``p_true`` ``(N, R, 3)``; ``u_v`` ``(N, R, 3)``
    commanded velocity (m/s); ``box``, ``box_velocity``, ``contact_force`` ``(N, R)``
    (m, m/s, N); ``stuck`` ``(N, R)`` bool.
    """
    n_trials, n_rows = p_d.shape
    mass = np.asarray(mass_kg, dtype=np.float64)
    static_limit = np.asarray(mu_static, dtype=np.float64) * mass * params.gravity
    kinetic_force = np.asarray(mu_kinetic, dtype=np.float64) * mass * params.gravity
    if np.any(static_limit < kinetic_force):
        raise ValueError("mu_static must be >= mu_kinetic")
    direction = np.ones((n_trials, 3))
    direction[:, 0] = coupling[:, 0]
    direction[:, 2] = coupling[:, 1]
    dt = 1.0 / (CONTROL_RATE_HZ * params.substeps)
    decay = math.exp(-dt / params.velocity_lag_s)
    ka, kp = params.ka, params.kp
    k_c, c_c = params.contact_stiffness, params.contact_damping

    p = np.array(start_m, dtype=np.float64, copy=True)
    v_p = np.zeros((n_trials, 3))
    box = p[:, 1].copy()
    box_v = np.zeros(n_trials)
    stuck = np.ones(n_trials, dtype=bool)
    contact = np.zeros(n_trials)
    target = np.array(start_m, dtype=np.float64, copy=True)
    target_v = np.zeros((n_trials, 3))

    out = {name: np.empty((n_trials, n_rows, 3))
           for name in ("p", "f_s", "f_r", "p_true", "u_v")}
    out.update({name: np.empty((n_trials, n_rows))
                for name in ("box", "box_velocity", "contact_force")})
    out["stuck"] = np.empty((n_trials, n_rows), dtype=bool)
    for row in range(n_rows):
        measured = p + position_noise[:, row]
        sensed = -contact[:, None] * direction + force_noise[:, row]
        target[:, 1] = p_d[:, row]
        target_v[:, 1] = v_d[:, row]
        reference = (kp * (measured - target) - target_v) / ka
        command = ka * (sensed - reference)
        out["p"][:, row] = measured
        out["f_s"][:, row] = sensed
        out["f_r"][:, row] = reference
        out["p_true"][:, row] = p
        out["u_v"][:, row] = command
        out["box"][:, row] = box
        out["box_velocity"][:, row] = box_v
        out["contact_force"][:, row] = contact
        out["stuck"][:, row] = stuck
        for _ in range(params.substeps):
            v_p = command + (v_p - command) * decay
            p = p + v_p * dt
            compression = p[:, 1] - box
            contact = np.where(
                compression > 0.0,
                np.maximum(k_c * compression + c_c * (v_p[:, 1] - box_v), 0.0), 0.0)
            sliding = ~stuck | (contact > static_limit)
            new_v = np.where(sliding, box_v + dt * (contact - kinetic_force) / mass, 0.0)
            restick = sliding & (new_v <= 0.0) & (contact <= static_limit)
            box_v = np.where(restick, 0.0, new_v)
            stuck = ~sliding | restick
            box = box + box_v * dt
    return out


@dataclass(frozen=True)
class TrialSpec:
    """One trial's physical setup and its random draws (noise arrays ``(N_ROWS, 3)``)."""

    mass_kg: float
    mu_static: float
    mu_kinetic: float
    amplitudes_m: tuple[float, float, float]
    start_m: tuple[float, float, float]
    coupling: tuple[float, float]
    position_noise: np.ndarray
    force_noise: np.ndarray


def draw_trial(
    mass_kg: float,
    surface: str | tuple[float, float],
    seed: int | Sequence[int],
    amplitudes_m: Sequence[float] | None = None,
    params: PushParams = PushParams(),
) -> TrialSpec:
    """Draw a trial's amplitudes, start, coupling and noise from ``default_rng(seed)``.

    ``surface`` is a name in :data:`SURFACES` or ``(mu_static, mu_kinetic)``. The draws are made
    in a fixed order whatever the arguments, so two trials with the same seed share their
    amplitudes (unless overridden) and noise.
    """
    mu_s, mu_k = SURFACES[surface] if isinstance(surface, str) else surface
    rng = np.random.default_rng(seed)
    drawn = rng.uniform(*AMPLITUDE_RANGE_M, size=3)
    start = np.asarray(START_POSITION_M) + rng.uniform(-START_JITTER_M, START_JITTER_M, 3)
    coupling = rng.uniform(-params.lateral_coupling, params.lateral_coupling, 2)
    position_noise = rng.normal(0.0, params.position_noise_m, (N_ROWS, 3))
    force_noise = rng.normal(0.0, params.force_noise_n, (N_ROWS, 3))
    amplitudes = drawn if amplitudes_m is None else np.asarray(amplitudes_m, dtype=np.float64)
    return TrialSpec(
        mass_kg=float(mass_kg), mu_static=float(mu_s), mu_kinetic=float(mu_k),
        amplitudes_m=(float(amplitudes[0]), float(amplitudes[1]), float(amplitudes[2])),
        start_m=(float(start[0]), float(start[1]), float(start[2])),
        coupling=(float(coupling[0]), float(coupling[1])),
        position_noise=position_noise, force_noise=force_noise)


def simulate_specs(
    specs: Sequence[TrialSpec],
    desired: tuple[np.ndarray, np.ndarray] | None = None,
    params: PushParams = PushParams(),
) -> dict[str, np.ndarray]:
    """Simulate several trials in one vectorised run; see :func:`simulate_batch` for outputs.

    ``desired`` optionally replaces every trial's three-phase trajectory by one given
    ``(p_d, v_d)`` pair of ``(N_ROWS,)`` arrays, relative to each trial's start (so ``p_d[0]``
    should be 0). Adds ``time`` ``(R,)`` (s), ``p_d`` and ``v_d`` ``(N, R)``.
    """
    starts = np.array([spec.start_m for spec in specs])
    if desired is None:
        pairs = [desired_trajectory(spec.amplitudes_m, spec.start_m[1]) for spec in specs]
        p_d = np.stack([pair[0] for pair in pairs])
        v_d = np.stack([pair[1] for pair in pairs])
    else:
        relative, velocity = (np.asarray(a, dtype=np.float64) for a in desired)
        if relative.shape != (N_ROWS,) or velocity.shape != (N_ROWS,):
            raise ValueError(f"desired p_d and v_d must be ({N_ROWS},) arrays")
        p_d = starts[:, 1:2] + relative[None, :]
        v_d = np.tile(velocity, (len(specs), 1))
    result = simulate_batch(
        mass_kg=np.array([spec.mass_kg for spec in specs]),
        mu_static=np.array([spec.mu_static for spec in specs]),
        mu_kinetic=np.array([spec.mu_kinetic for spec in specs]),
        start_m=starts, p_d=p_d, v_d=v_d,
        position_noise=np.stack([spec.position_noise for spec in specs]),
        force_noise=np.stack([spec.force_noise for spec in specs]),
        coupling=np.array([spec.coupling for spec in specs]),
        params=params)
    result["time"] = np.arange(N_ROWS) / CONTROL_RATE_HZ
    result["p_d"] = p_d
    result["v_d"] = v_d
    return result


def simulate_trial(
    mass_kg: float,
    surface: str | tuple[float, float],
    seed: int | Sequence[int],
    *,
    amplitudes_m: Sequence[float] | None = None,
    desired: tuple[np.ndarray, np.ndarray] | None = None,
    params: PushParams = PushParams(),
) -> dict[str, np.ndarray]:
    """Simulate one trial (R = 4000 rows at 200 Hz).

    ``surface``: a name in :data:`SURFACES` or ``(mu_static, mu_kinetic)``. ``amplitudes_m``
    overrides the three drawn phase lengths; ``desired`` = ``(p_d, v_d)`` ``(R,)`` replaces the
    whole trajectory (relative to the start). Returns ``time`` ``(R,)`` s; ``p``, ``f_s``,
    ``f_r``, ``p_true``, ``u_v`` ``(R, 3)`` (measured position m, sensed force N, reference
    force N, true position m, commanded velocity m/s); ``p_d``, ``v_d``, ``box``,
    ``box_velocity``, ``contact_force`` ``(R,)``; ``stuck`` ``(R,)`` bool.
    """
    spec = draw_trial(mass_kg, surface, seed, amplitudes_m, params)
    batch = simulate_specs([spec], desired, params)
    return {name: values if name == "time" else values[0] for name, values in batch.items()}
