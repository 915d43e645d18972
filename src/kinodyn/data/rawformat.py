"""The authors' raw file format, in one place: what ingest reads and the simulator writes.

A trial is a folder ``<split folder>/<day>/<trial>/`` of ``rostopic echo -p`` CSV exports (one
per topic) whose first line is a header starting with ``%time``; every file of a trial has the
same rows (same ``field.header.seq``). A semicolon-separated descriptions file gives each
trial's metadata.
"""

from __future__ import annotations

import math

TIME_COLUMN = "%time"
SEQ_COLUMN = "field.header.seq"
STAMP_COLUMN = "field.header.stamp"
FRAME_COLUMN = "field.header.frame_id"
#: The leading columns of every topic file.
HEADER_COLUMNS: tuple[str, ...] = (TIME_COLUMN, SEQ_COLUMN, STAMP_COLUMN, FRAME_COLUMN)
SPLIT_FOLDERS: tuple[str, ...] = ("train", "test", "generalization_train", "generalization_test")

#: Header lines of the topic files: a 3-vector (positions.txt, f_ref.txt), the planar arm's
#: joint states (joint_states.txt), a wrench (forces.txt).
VECTOR_HEADER = ",".join((*HEADER_COLUMNS, "field.vector.x", "field.vector.y", "field.vector.z"))
JOINT_HEADER = ",".join((*HEADER_COLUMNS, "field.position0", "field.position1",
                         "field.velocity0", "field.velocity1"))
WRENCH_HEADER = ",".join((*HEADER_COLUMNS, "field.wrench.force.x", "field.wrench.force.y",
                          "field.wrench.force.z", "field.wrench.torque.x",
                          "field.wrench.torque.y", "field.wrench.torque.z"))

DESCRIPTION_SEPARATOR = ";"
#: Columns of the descriptions file that ingest reads -> its names for them.
DESCRIPTION_COLUMNS: dict[str, str] = {
    "Folder name": "trial",
    "Ka": "Ka",
    "Duration (s)": "duration_s",
    "Sawing range (m)": "sawing_range_m",
    "Repetitions": "repetitions",
    "Z decrements (m)": "z_step_m",
    "Object": "object",
}
#: The columns every descriptions file needs; the others are optional (unknown where absent).
REQUIRED_DESCRIPTION_COLUMNS: tuple[str, ...] = ("Folder name", "Object")
#: The header line of the simulated pushing data's descriptions (the cutting columns, read by
#: ingest, then the pushing ones).
DESCRIPTION_HEADER = DESCRIPTION_SEPARATOR.join(
    (*DESCRIPTION_COLUMNS, "Surface", "Added mass (g)", "Mass (g)"))

#: What to do when the raw data is absent.
GET_DATA_HINT = (
    "get the authors' data with `dvc get https://github.com/imitsioni/interpretable_manipulation "
    "data/cutting_datasets -o data/raw/cutting_datasets` (and data/dataset_descriptions.csv "
    "beside it), or point dataset.raw_dir at a copy"
)


# How ingest reads a cell, and why it refuses one (the stream of kinodyn.online checks its
# rows with the same functions).
def cell_reason(cell: str, integer: bool) -> str:
    """Why a text cell is refused: the reason of the
    :class:`~kinodyn.errors.RawDataError` that ingest raises."""
    kind = "NaN or infinite value" if is_special_float(cell) else "non-numeric cell"
    expected = "a 64-bit integer" if integer else "a finite number"
    return f"{kind} {cell!r} (expected {expected})"


def backwards_reason(stamp: object, previous: object) -> str:
    """The reason of the :class:`~kinodyn.errors.RawDataError` for a timestamp
    earlier than the row's before."""
    return f"timestamp goes backwards ({stamp} after {previous})"


def parse_cell(cell: str, integer: bool) -> int | float:
    """One text cell as ingest reads it: a 64-bit integer, or a finite float (ValueError with
    :func:`cell_reason` otherwise). The stream of :class:`kinodyn.online.Predictor` checks its
    rows with it, so a row gets the error its file line would."""
    if integer:
        if is_integer_text(cell):
            return int(cell)
        raise ValueError(cell_reason(cell, integer))
    try:
        value = float(cell)
    except ValueError:
        raise ValueError(cell_reason(cell, integer)) from None
    if not math.isfinite(value):
        raise ValueError(cell_reason(cell, integer))
    return value


def is_integer_text(cell: str) -> bool:
    """Whether a text cell is a 64-bit integer (signs and surrounding blanks allowed)."""
    text = cell.strip()
    digits = text[1:] if text[:1] in "+-" else text
    return digits.isascii() and digits.isdigit() and -(2**63) <= int(text) < 2**63


def is_special_float(cell: str) -> bool:
    """Whether a text cell is NaN or infinite (``'nan'``, ``'-inf'``...)."""
    try:
        return not math.isfinite(float(cell))
    except ValueError:
        return False
