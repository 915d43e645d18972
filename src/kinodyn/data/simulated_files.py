"""The simulated pushing dataset as files: trial layout, topic files and descriptions, in the
authors' raw format (:mod:`kinodyn.data.rawformat`); the physics is :mod:`kinodyn.data.simulator`.
"""

from __future__ import annotations

import datetime
import logging
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from kinodyn.data.rawformat import (
    DESCRIPTION_HEADER,
    DESCRIPTION_SEPARATOR,
    JOINT_HEADER,
    VECTOR_HEADER,
    WRENCH_HEADER,
)
from kinodyn.data.sensors import stamp_jitter_ns
from kinodyn.data.simulator import (
    ADDED_MASSES_G,
    BOX_MASS_KG,
    CONTROL_RATE_HZ,
    N_COMBINATIONS,
    PHASE_DURATION_S,
    SURFACE_LABELS,
    SURFACE_NAMES,
    SURFACES,
    PushParams,
    TrialSpec,
    draw_trial,
    frictionless,
    simulate_specs,
)
from kinodyn.pipeline.artifacts import write_npz

logger = logging.getLogger(__name__)

#: The simulator's parameters (a frozen value, shared as the default).
DEFAULT_PUSH = PushParams()

DATASET_FOLDER = "pushing_datasets"
DESCRIPTIONS_FILE = "pushing_descriptions.csv"
#: The frictionless replay beside the trials (:func:`write_pushing_dataset` with ``replay``).
CONTACT_FILE = "pushing_contact.npz"
#: Half-width of the uniform jitter of each row's stamp (s): kinodyn.data.sensors.
STAMP_JITTER_S = 0.00015
DEFAULT_HELD_OUT = "felt"
TEST_FRACTION = 0.25
FIRST_DAY = datetime.date(2020, 10, 5)
SEQ_RANGE: tuple[int, int] = (100, 2000)
MS_NS = 1_000_000
#: ``field.header.stamp`` offset of each file within a controller tick (ns).
STAMP_OFFSET_NS: dict[str, int] = {"positions.txt": 0, "forces.txt": 120_000,
                                   "f_ref.txt": 240_000, "joint_states.txt": 360_000}
#: The arm that carries the pusher, seen from above: a planar two-link arm in the x-y plane,
#: shoulder at the origin, links (m). Its joint states go to ``joint_states.txt``.
ARM_LINKS_M: tuple[float, float] = (0.45, 0.40)
#: sigma of the joint-velocity noise (rad/s), like an encoder's differentiated reading.
JOINT_VELOCITY_NOISE = 2e-4
#: ``%time`` = stamp + a latency drawn uniformly from this range (ns).
LATENCY_NS: tuple[int, int] = (40_000, 400_000)


@dataclass(frozen=True)
class DatasetTrial:
    """Where and what one written trial is."""

    index: int
    trial_id: str  #: ``<day>/<trial>``
    surface: str
    added_mass_g: int
    folders: tuple[str, ...]


def trial_layout(n_trials: int, seed: int, held_out: str) -> list[DatasetTrial]:
    """The trial ids, setups and split folders of :func:`write_pushing_dataset`.

    Random split: ``round(n_trials * TEST_FRACTION)`` trials, chosen by
    ``default_rng([seed, n_trials, 1]).permutation``, go to ``test``, the rest to ``train``.
    Generalisation split: every ``held_out`` trial in ``generalization_test``, the rest in
    ``generalization_train``.
    """
    if held_out not in SURFACES:
        raise ValueError(f"unknown surface {held_out!r} (known: {', '.join(SURFACES)})")
    n_test = round(n_trials * TEST_FRACTION)
    test = set(np.random.default_rng([seed, n_trials, 1]).permutation(n_trials)[:n_test].tolist())
    layout = []
    for index in range(n_trials):
        combination, repetition = index % N_COMBINATIONS, index // N_COMBINATIONS
        surface = SURFACE_NAMES[combination % len(SURFACE_NAMES)]
        day = FIRST_DAY + datetime.timedelta(days=repetition)
        folders = ("test" if index in test else "train",
                   "generalization_test" if surface == held_out else "generalization_train")
        layout.append(DatasetTrial(
            index=index, trial_id=f"{day:%d_%m}/{combination + 1:02d}", surface=surface,
            added_mass_g=ADDED_MASSES_G[combination % len(ADDED_MASSES_G)], folders=folders))
    return layout


def _vector_text(header: str, seq: np.ndarray, stamps: np.ndarray, times: np.ndarray,
                 values: np.ndarray, suffix: str = "") -> bytes:
    """One topic file: ``seq``, ``stamps``, ``times`` ``(R,)`` int64, ``values`` ``(R, K)``."""
    lines = [header]
    lines.extend(
        f"{t},{s},{st}," + "".join(f",{v:.12g}" for v in row) + suffix
        for t, s, st, row in zip(times.tolist(), seq.tolist(), stamps.tolist(),
                                 values.tolist(), strict=True))
    return ("\n".join(lines) + "\n").encode("utf-8")


def planar_arm_joints(xy: np.ndarray, links: tuple[float, float] = ARM_LINKS_M) -> np.ndarray:
    """Inverse kinematics of the planar two-link arm: ``(R, 2)`` x, y (m) -> ``(R, 2)`` q (rad).

    ``q = (shoulder, elbow)`` with the elbow angle in ``[0, pi]`` (one branch, no flips); the
    forward kinematics is ``x = l1 cos q1 + l2 cos(q1 + q2)``, ``y = l1 sin q1 +
    l2 sin(q1 + q2)``. A point out of reach is a ValueError.
    """
    l1, l2 = links
    x, y = xy[:, 0], xy[:, 1]
    cos_elbow = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if np.any(np.abs(cos_elbow) > 1.0):
        raise ValueError(f"a position is out of the arm's reach (links {l1} m and {l2} m)")
    elbow = np.arccos(cos_elbow)
    shoulder = np.arctan2(y, x) - np.arctan2(l2 * np.sin(elbow), l1 + l2 * np.cos(elbow))
    return np.column_stack([shoulder, elbow])


def joint_states(p_true: np.ndarray, time_s: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``(R, 4)`` q1, q2 (rad) and their velocities (rad/s) of a trial's true positions.

    ``p_true`` is ``(R, 3)`` at the times ``time_s`` ``(R,)``; velocities are central
    differences of the unwrapped q in those times (one-sided at the ends) plus
    N(0, JOINT_VELOCITY_NOISE^2) noise drawn from ``rng``.
    """
    q = planar_arm_joints(p_true[:, :2])
    # differences of the unwrapped angles: a shoulder passing +-pi turns on, it does not jump
    velocity = np.gradient(np.unwrap(q, axis=0), time_s, axis=0)
    velocity = velocity + rng.normal(0.0, JOINT_VELOCITY_NOISE, velocity.shape)
    return np.column_stack([q, velocity])


def trial_files(result: dict[str, np.ndarray], row: int, trial: DatasetTrial,
                seed: int) -> dict[str, bytes]:
    """The bytes of ``positions.txt``, ``forces.txt``, ``f_ref.txt`` and ``joint_states.txt``.

    Timestamps: stamp of row k = trial start (10:00 UTC of its day + 90 s per trial) + the
    controller's tick k (:func:`kinodyn.data.simulator.controller_ticks`) + a jitter
    ``U(-0.15, 0.15) ms`` (the same on every file, :mod:`kinodyn.data.sensors`) + a per-file
    offset; ``%time`` = stamp + a latency; both from ``default_rng([seed, index, 2])``;
    ``field.header.seq`` counts up from a drawn start, the same on every file. The joint states
    (:func:`joint_states`, the paper's nine features do not use them) draw their noise and
    latencies from ``default_rng([seed, index, 3])``, so the other three files are what they
    were before the arm was added.
    """
    rng = np.random.default_rng([seed, trial.index, 2])
    day = FIRST_DAY + datetime.timedelta(days=trial.index // N_COMBINATIONS)
    midnight = datetime.datetime(day.year, day.month, day.day, tzinfo=datetime.timezone.utc)
    start_s = int(midnight.timestamp()) + 10 * 3600 + 90 * (trial.index % N_COMBINATIONS)
    start_ns = start_s * 1_000_000_000
    n_rows = int(result["rows"][row])
    time_s = result["time"][row, :n_rows]
    seq = rng.integers(*SEQ_RANGE) + np.arange(n_rows, dtype=np.int64)
    ticks = start_ns + MS_NS * np.round(time_s * 1000).astype(np.int64)
    ticks = ticks + stamp_jitter_ns(rng, n_rows, STAMP_JITTER_S)
    files = {}
    for name, header, values, suffix in (
        ("positions.txt", VECTOR_HEADER, result["p"][row, :n_rows], ""),
        ("forces.txt", WRENCH_HEADER, result["f_s"][row, :n_rows], ",0.0,0.0,0.0"),
        ("f_ref.txt", VECTOR_HEADER, result["f_r"][row, :n_rows], ""),
    ):
        stamps = ticks + STAMP_OFFSET_NS[name]
        times = stamps + rng.integers(*LATENCY_NS, size=n_rows)
        files[name] = _vector_text(header, seq, stamps, times, values, suffix)
    joint_rng = np.random.default_rng([seed, trial.index, 3])
    name = "joint_states.txt"
    values = joint_states(result["p_true"][row, :n_rows], time_s, joint_rng)
    stamps = ticks + STAMP_OFFSET_NS[name]
    times = stamps + joint_rng.integers(*LATENCY_NS, size=n_rows)
    files[name] = _vector_text(JOINT_HEADER, seq, stamps, times, values)
    return files


def _decimal(value: float) -> str:
    """Decimal-comma text of a number (``0,005``, ``4,5``, ``0``)."""
    text = np.format_float_positional(float(value), unique=True, trim="-")
    return text.replace(".", ",")


def descriptions_text(layout: Sequence[DatasetTrial], ka: float) -> bytes:
    """``pushing_descriptions.csv``: ``;``-separated, decimal commas, CRLF, one row per trial.

    The cutting columns are kept so :func:`kinodyn.data.descriptions.read_descriptions` reads
    it: Ka, Duration (s) = a pushing phase's typical length (6.5 s: the phases are drawn per
    trial, three in 20 s), sawing range / repetitions / z step
    = 0, Object = the surface name; then Surface (readable name), Added mass (g), Mass (g).
    """
    lines = [DESCRIPTION_HEADER]
    for trial in sorted(layout, key=lambda t: t.trial_id):
        cells = [trial.trial_id, _decimal(ka), _decimal(PHASE_DURATION_S), "0", "0", "0",
                 trial.surface, SURFACE_LABELS[trial.surface], str(trial.added_mass_g),
                 str(round(BOX_MASS_KG * 1000) + trial.added_mass_g)]
        lines.append(DESCRIPTION_SEPARATOR.join(cells))
    return ("\r\n".join(lines) + "\r\n").encode("utf-8")


def write_pushing_dataset(
    root: Path,
    seed: int = 0,
    n_trials: int = 48,
    *,
    held_out: str = DEFAULT_HELD_OUT,
    params: PushParams = DEFAULT_PUSH,
    overwrite: bool = False,
    replay: bool = False,
) -> Path:
    """Simulate ``n_trials`` pushing trials and write them in the authors' layout.

    Writes ``root/pushing_datasets/{train,test,generalization_train,generalization_test}/
    <day>/<trial>/{positions,forces,f_ref,joint_states}.txt`` (each trial in one random-split
    folder and one generalisation folder, byte-identical) and ``root/pushing_descriptions.csv``.
    An existing ``root/pushing_datasets`` is an error unless ``overwrite`` (then it is
    replaced). With ``replay`` it also writes ``root/pushing_contact.npz``
    (:func:`contact_table`). Returns the raw directory ``root/pushing_datasets``.
    """
    if n_trials < 1:
        raise ValueError(f"n_trials must be >= 1, got {n_trials}")
    root = Path(root)
    raw_dir = root / DATASET_FOLDER
    if raw_dir.exists():
        if not overwrite:
            raise FileExistsError(f"{raw_dir} exists; pass overwrite=True to replace it")
        shutil.rmtree(raw_dir)
    layout = trial_layout(n_trials, seed, held_out)
    used = {folder for trial in layout for folder in trial.folders}
    empty = [f for f in ("train", "test", "generalization_train", "generalization_test")
             if f not in used]
    if empty:
        logger.warning("split folders %s get no trials (n_trials=%d); ingest will refuse them",
                       ", ".join(empty), n_trials)
    specs = [draw_trial(BOX_MASS_KG + trial.added_mass_g / 1000, trial.surface,
                        [seed, trial.index], params) for trial in layout]
    result = simulate_specs(specs, params=params)
    for row, trial in enumerate(layout):
        files = trial_files(result, row, trial, seed)
        for folder in trial.folders:
            target = raw_dir / folder / trial.trial_id
            target.mkdir(parents=True, exist_ok=True)
            for name, data in files.items():
                (target / name).write_bytes(data)
    (root / DESCRIPTIONS_FILE).write_bytes(descriptions_text(layout, params.ka))
    if replay:
        replayed = simulate_specs([frictionless(spec) for spec in specs], params=params)
        write_npz(root / CONTACT_FILE, contact_table(layout, specs, result, replayed))
    logger.info("wrote %d simulated pushing trials to %s", n_trials, raw_dir)
    return raw_dir


def phase_rows(specs: Sequence[TrialSpec]) -> dict[str, np.ndarray]:
    """Where each trial's rows lie in its plan: ``phase`` ``(N, R)`` int8 (the phase commanding
    the row, -1 in a rest or past the trial's rows) and ``ramp_end`` ``(N, R)`` bool (the row
    is in a phase's final ramp, the command slowing to 0); R the most rows of a trial."""
    n_rows = max(len(spec.ticks_ms) for spec in specs)
    phase = np.full((len(specs), n_rows), -1, dtype=np.int8)
    ramp_end = np.zeros((len(specs), n_rows), dtype=bool)
    step_ms = 1000 // CONTROL_RATE_HZ
    for index, spec in enumerate(specs):
        ticks = spec.ticks_ms
        for number, item in enumerate(spec.phases):
            last_ms = item.last * step_ms
            inside = np.flatnonzero((ticks >= item.first * step_ms) & (ticks <= last_ms))
            phase[index, inside] = number
            ramp_ms = (item.last - round(item.ramp_s * CONTROL_RATE_HZ)) * step_ms
            ramp_end[index, inside[ticks[inside] >= ramp_ms]] = True
    return {"phase": phase, "ramp_end": ramp_end}


def contact_table(layout: Sequence[DatasetTrial], specs: Sequence[TrialSpec],
                  result: dict[str, np.ndarray],
                  replayed: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The trials' hidden state and their frictionless replay, for the report's causes of
    inhibition and its hidden-state oracle (:mod:`kinodyn.report.contact`,
    :func:`kinodyn.learn.baselines.hidden_state_oracle`): ``trial``, ``surface`` ``(N,)`` str,
    ``added_mass_g`` and ``rows`` (each trial's) ``(N,)`` int64; ``(N, R)`` at the controller's
    rows, past a trial's rows NaN, False or -1: ``time_s`` (s from the trial's start, its
    ticks), ``p_y`` and ``p_y_frictionless`` float64, the
    measured y (m) the label reads, with friction (as written to positions.txt) and without;
    what only the simulator knows: ``stuck`` bool, the box's ``box_velocity`` (m/s), the
    ``contact_force`` (N) and the ``static_limit`` that breaks the box away (N), the commanded
    ``v_d`` (m/s), and :func:`phase_rows`."""
    return {"trial": np.array([t.trial_id for t in layout]),
            "surface": np.array([t.surface for t in layout]),
            "added_mass_g": np.array([t.added_mass_g for t in layout], dtype=np.int64),
            "rows": result["rows"], "time_s": result["time"],
            "p_y": result["p"][:, :, 1], "p_y_frictionless": replayed["p"][:, :, 1],
            "stuck": result["stuck"], "box_velocity": result["box_velocity"],
            "contact_force": result["contact_force"], "static_limit": result["static_limit"],
            "v_d": result["v_d"], **phase_rows(specs)}
