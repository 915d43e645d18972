"""Write small synthetic raw datasets in the authors' exact file format (a helper, not tests).

The files look like the ``rostopic echo -p`` exports of the real trials (see
``shared/data/README.md``): a header starting with ``%time``, one row per message, integer
nanosecond timestamps, ``field.header.seq`` counting up from ``seq_start`` on every file,
an empty ``field.header.frame_id``. The default values are short decimals whose row ``i`` is
easy to compute by hand (see :func:`default_positions` and friends), so tests can compare
parsed values exactly.

A freshly written file has its header on line 1 and data row ``i`` (0-based) on line
``i + 2``; :func:`data_line` says so. Tests corrupt files with :func:`set_cell`,
:func:`replace_line`, :func:`insert_line` or by editing the text themselves.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

POSITIONS_HEADER = (
    "%time,field.header.seq,field.header.stamp,field.header.frame_id,"
    "field.vector.x,field.vector.y,field.vector.z"
)
FORCES_HEADER = (
    "%time,field.header.seq,field.header.stamp,field.header.frame_id,"
    "field.wrench.force.x,field.wrench.force.y,field.wrench.force.z,"
    "field.wrench.torque.x,field.wrench.torque.y,field.wrench.torque.z"
)
F_REF_HEADER = POSITIONS_HEADER
HEADERS: dict[str, str] = {
    "positions.txt": POSITIONS_HEADER,
    "forces.txt": FORCES_HEADER,
    "f_ref.txt": F_REF_HEADER,
}
FILES: tuple[str, ...] = tuple(HEADERS)
SPLIT_FOLDERS: tuple[str, ...] = ("train", "test", "generalization_train", "generalization_test")
OBJECTS: tuple[str, ...] = ("zucchini", "potato", "carrot")

SEQ_START = 799
T0_NS = 1_588_764_048_000_000_000
DT_NS = 4_000_000  # 4 ms between rows
#: ``%time`` of row i in a file is T0_NS + i * DT_NS + FILE_OFFSET_NS[file].
FILE_OFFSET_NS: dict[str, int] = {"positions.txt": 0, "forces.txt": 100_000, "f_ref.txt": 200_000}
#: ``field.header.stamp`` is ``%time`` minus this.
STAMP_LAG_NS = 50_000

DESCRIPTIONS_HEADER = (
    "Folder name;Ka;Duration (s);Sawing range (m);Repetitions;Z decrements (m);Object"
)
#: The cells after the folder name of every written description row: Ka = 0.001,
#: duration 2 s, sawing range 0.03 m, 1 repetition, z step 0.02 m (then the object).
DESCRIPTION_CELLS: tuple[str, ...] = ("0,001", "2", "0,03", "1", "0,02")


def default_positions(n_rows: int) -> np.ndarray:
    """Row i is (0.5, 0.01 i, 0.2 - 0.001 i), rounded to 6 decimals (metres)."""
    i = np.arange(n_rows)
    return np.round(np.column_stack([np.full(n_rows, 0.5), 0.01 * i, 0.2 - 0.001 * i]), 6)


def default_forces(n_rows: int) -> np.ndarray:
    """Row i is (0.0, 1.0 + 0.5 i, -2.0 - 0.25 i) (newtons)."""
    i = np.arange(n_rows)
    return np.round(np.column_stack([np.zeros(n_rows), 1.0 + 0.5 * i, -2.0 - 0.25 * i]), 6)


def default_f_ref(n_rows: int) -> np.ndarray:
    """Row i is (0.0, -1.5, 1.0 + 0.1 i), rounded to 6 decimals (newtons)."""
    i = np.arange(n_rows)
    return np.round(np.column_stack([np.zeros(n_rows), np.full(n_rows, -1.5), 1.0 + 0.1 * i]), 6)


def format_number(value: float) -> str:
    """Shortest decimal text that reads back as exactly ``value`` (``0.5``, ``2.0``, ``-0.01``)."""
    return np.format_float_positional(float(value), unique=True, trim="0")


def data_line(row: int) -> int:
    """1-based line of 0-based data row ``row`` in a freshly written file."""
    return row + 2


def _check_values(name: str, values: np.ndarray, n_rows: int) -> np.ndarray:
    values = np.asarray(values, dtype=np.float64)
    if values.shape != (n_rows, 3):
        raise ValueError(f"{name} must have shape ({n_rows}, 3), got {values.shape}")
    return values


def topic_text(
    file: str,
    values: np.ndarray,
    *,
    seq_start: int = SEQ_START,
    t0_ns: int = T0_NS,
    dt_ns: int = DT_NS,
    line_end: str = "\n",
    trailing_blank_line: bool = False,
) -> str:
    """The text of one topic file (``positions.txt``, ``forces.txt`` or ``f_ref.txt``)."""
    lines = [HEADERS[file]]
    for i, row in enumerate(np.asarray(values, dtype=np.float64)):
        time_ns = t0_ns + i * dt_ns + FILE_OFFSET_NS[file]
        cells = [str(time_ns), str(seq_start + i), str(time_ns - STAMP_LAG_NS), ""]
        cells += [format_number(v) for v in row]
        if file == "forces.txt":
            cells += ["0.0", "0.0", "0.0"]  # torques, unused by the paper
        lines.append(",".join(cells))
    text = line_end.join(lines) + line_end
    return text + line_end if trailing_blank_line else text


def write_trial(
    folder: Path,
    n_rows: int,
    positions: np.ndarray | None = None,
    forces: np.ndarray | None = None,
    f_ref: np.ndarray | None = None,
    *,
    seq_start: int = SEQ_START,
    t0_ns: int = T0_NS,
    dt_ns: int = DT_NS,
    line_end: str = "\n",
    trailing_blank_line: bool = False,
    files: Sequence[str] = FILES,
) -> Path:
    """Write positions.txt, forces.txt and f_ref.txt of one trial into ``folder``.

    ``positions``, ``forces`` and ``f_ref`` are ``(n_rows, 3)`` arrays (defaults: the
    ``default_*`` functions). Only the files named in ``files`` are written (to test a missing
    one). Returns ``folder``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    arrays = {
        "positions.txt": default_positions(n_rows) if positions is None else positions,
        "forces.txt": default_forces(n_rows) if forces is None else forces,
        "f_ref.txt": default_f_ref(n_rows) if f_ref is None else f_ref,
    }
    for file in files:
        values = _check_values(file, arrays[file], n_rows)
        text = topic_text(file, values, seq_start=seq_start, t0_ns=t0_ns, dt_ns=dt_ns,
                          line_end=line_end, trailing_blank_line=trailing_blank_line)
        (folder / file).write_bytes(text.encode("utf-8"))
    return folder


def descriptions_text(objects: Mapping[str, str]) -> str:
    """``dataset_descriptions.csv`` text (``;``, decimal commas, CRLF), one row per trial."""
    lines = [DESCRIPTIONS_HEADER]
    lines += [";".join([trial, *DESCRIPTION_CELLS, obj]) for trial, obj in objects.items()]
    return "\r\n".join(lines) + "\r\n"


def write_dataset(
    root: Path,
    trials: Mapping[str, Mapping[str, object]],
    descriptions: Mapping[str, str] | None = None,
) -> Path:
    """Lay out ``root/cutting_datasets/<split folder>/<day>/<trial>/`` and the descriptions.

    ``trials`` maps a trial id ``"<day>/<trial>"`` to its spec: ``"folders"`` (the split
    folders that hold it, default ``("train",)``), ``"object"`` (default ``"zucchini"``) and
    any keyword of :func:`write_trial` (``n_rows`` defaults to 6). Every folder of a trial gets
    byte-identical files. ``descriptions`` maps trial id to object and is written as
    ``root/dataset_descriptions.csv``; ``None`` describes every trial with its spec's object.
    Returns the raw directory ``root/cutting_datasets``.
    """
    raw_dir = Path(root) / "cutting_datasets"
    raw_dir.mkdir(parents=True, exist_ok=True)
    objects: dict[str, str] = {}
    for trial_id, spec in trials.items():
        options = dict(spec)
        folders = options.pop("folders", ("train",))
        objects[trial_id] = str(options.pop("object", "zucchini"))
        n_rows = int(options.pop("n_rows", 6))
        for folder in folders:  # type: ignore[union-attr]
            if folder not in SPLIT_FOLDERS:
                raise ValueError(f"unknown split folder {folder!r}")
            write_trial(raw_dir / str(folder) / trial_id, n_rows, **options)  # type: ignore[arg-type]
    described = objects if descriptions is None else dict(descriptions)
    descriptions_path(root).write_bytes(descriptions_text(described).encode("utf-8"))
    return raw_dir


def descriptions_path(root: Path) -> Path:
    """Where :func:`write_dataset` puts ``dataset_descriptions.csv``."""
    return Path(root) / "dataset_descriptions.csv"


def minimal_trials(n_rows: int = 6) -> dict[str, dict[str, object]]:
    """Three trials that fill every split of ``ingest`` (objects zucchini, potato, carrot).

    random: train 06_05/01, 06_05/02, test 12_05/01; zucchini_out: train 06_05/02, 12_05/01,
    test 06_05/01; each loo_<object> fold tests its one trial and trains on the other two.
    """
    return {
        "06_05/01": {"folders": ("train", "generalization_test"), "object": "zucchini",
                     "n_rows": n_rows},
        "06_05/02": {"folders": ("train", "generalization_train"), "object": "potato",
                     "n_rows": n_rows},
        "12_05/01": {"folders": ("test", "generalization_train"), "object": "carrot",
                     "n_rows": n_rows},
    }


# --- corrupting a written file -------------------------------------------------------------


def _split(path: Path) -> tuple[list[str], str]:
    text = Path(path).read_bytes().decode("utf-8")
    line_end = "\r\n" if "\r\n" in text else "\n"
    lines = text.split(line_end)
    if lines and lines[-1] == "":
        lines.pop()
    return lines, line_end


def _join(path: Path, lines: list[str], line_end: str) -> None:
    Path(path).write_bytes((line_end.join(lines) + line_end).encode("utf-8"))


def read_lines(path: Path) -> list[str]:
    """The file's lines without their line ends (line n is ``read_lines(path)[n - 1]``)."""
    return _split(path)[0]


def replace_line(path: Path, line: int, text: str | None) -> None:
    """Replace 1-based ``line`` by ``text`` (``None`` deletes it), keeping the line ends."""
    lines, line_end = _split(path)
    if text is None:
        del lines[line - 1]
    else:
        lines[line - 1] = text
    _join(path, lines, line_end)


def insert_line(path: Path, line: int, text: str) -> None:
    """Insert ``text`` so that it becomes 1-based ``line``."""
    lines, line_end = _split(path)
    lines.insert(line - 1, text)
    _join(path, lines, line_end)


def set_cell(path: Path, line: int, column: str, text: str) -> None:
    """Set the cell of header column ``column`` on 1-based ``line`` to ``text``."""
    lines, line_end = _split(path)
    index = lines[0].split(",").index(column)
    cells = lines[line - 1].split(",")
    cells[index] = text
    lines[line - 1] = ",".join(cells)
    _join(path, lines, line_end)
