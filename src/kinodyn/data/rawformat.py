"""The authors' raw file format, in one place: what ingest reads and the simulator writes.

A trial is a folder ``<split folder>/<day>/<trial>/`` of ``rostopic echo -p`` CSV exports (one
per topic) whose first line is a header starting with ``%time``; every file of a trial has the
same rows (same ``field.header.seq``). A semicolon-separated descriptions file gives each
trial's metadata.
"""

from __future__ import annotations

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
