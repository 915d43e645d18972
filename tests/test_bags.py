"""ROS bags as trials (kinodyn.data.bags): the real cutting trials written as ROS 1, ROS 2
sqlite3 and ROS 2 MCAP bags ingest to exactly the CSV rows; topics at their own rates, with
jitter, align as hand-computed; each bad bag is one line naming bag, topic, field and stamp.

Every bag is written here with rosbags' writers (kinodyn.data.bagwriter): no ROS, no download.
"""

from __future__ import annotations

import copy
import re
import shutil
import sqlite3
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import PROJECT_ROOT

from kinodyn.config import compose_params
from kinodyn.data.bags import read_bag_trial, topic_layout
from kinodyn.data.bagsource import BagSource
from kinodyn.data.bagwriter import TopicTable, csv_trial_tables, write_bag
from kinodyn.data.ingest import ingest
from kinodyn.errors import BagDataError, ConfigError
from kinodyn.names.features import PAPER_FEATURES, layout_from_params
from kinodyn.pipeline.params import BagParams, read_params, read_section

#: Two real trials, one per side of the random split (901 and 860 rows).
REAL_TRIALS = {"train": "06_05/02", "test": "06_05/01"}
#: The message type of each topic of the guide's Franka mapping.
FRANKA_TYPES = {"/cartesian_pose": "geometry_msgs/msg/PoseStamped",
                "/franka_state_controller/F_ext": "geometry_msgs/msg/WrenchStamped",
                "/cutting_controller/f_ref": "geometry_msgs/msg/Vector3Stamped"}
OPTIONS = {"objects": [], "unknown_object_fold": None, "generalization_split": None}
GUIDE = PROJECT_ROOT / "docs" / "own-data.md"


def guide_bag_section() -> dict:
    """The guide's Franka ``dataset`` keys (its YAML block with ``source: bag``)."""
    (block,) = [b for b in re.findall(r"```yaml\n(.*?)```", GUIDE.read_text(), flags=re.S)
                if "source: bag" in b]
    return yaml.safe_load(block)["dataset"]


FRANKA = read_section(BagParams, guide_bag_section()["bag"], "dataset.bag")


@pytest.fixture(scope="module")
def real_raw(real_data: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The two real trials as CSV folders (``csv``) and as bags of each format."""
    root = tmp_path_factory.mktemp("bags")
    raws = {"csv": root / "csv"}
    tables = {}
    for side, trial in REAL_TRIALS.items():
        source = real_data / "cutting_datasets" / side / trial
        (raws["csv"] / side / trial).parent.mkdir(parents=True, exist_ok=True)
        (raws["csv"] / side / trial).symlink_to(source)
        tables[side] = csv_trial_tables(source, PAPER_FEATURES, FRANKA.topics, FRANKA_TYPES)
    for fmt in ("ros1", "sqlite3", "mcap"):
        raws[fmt] = root / fmt
        for side, trial in REAL_TRIALS.items():
            path = raws[fmt] / side / (f"{trial}.bag" if fmt == "ros1" else trial)
            path.parent.mkdir(parents=True, exist_ok=True)
            write_bag(path, tables[side], fmt)
    (root / "descriptions.csv").write_text("Folder name;Object\r\n")
    return raws


def bag_source(bag: BagParams = FRANKA) -> BagSource:
    return BagSource(PAPER_FEATURES, bag.topics, bag.max_age_s, bag.typestore)


@pytest.mark.parametrize("fmt", ["ros1", "sqlite3", "mcap"])
def test_bags_of_real_trials_ingest_to_the_csv_rows(real_raw: dict[str, Path], fmt: str) -> None:
    descriptions = real_raw["csv"].parent / "descriptions.csv"
    csv = ingest(real_raw["csv"], descriptions, layout=PAPER_FEATURES, **OPTIONS)
    bags = ingest(real_raw[fmt], descriptions, layout=PAPER_FEATURES, source=bag_source(),
                  **OPTIONS)
    expected = csv.rows
    if fmt != "ros1":  # ROS 2 headers have no seq: the reference message's number instead
        assert bags.rows["seq"].tolist() == expected["row"].tolist()
        expected = expected.assign(seq=expected["row"].astype(np.int64))
    pd.testing.assert_frame_equal(bags.rows, expected, check_exact=True)
    assert bags.splits == csv.splits
    same = [c for c in csv.trials.columns if c != "sha256"]
    pd.testing.assert_frame_equal(bags.trials[same], csv.trials[same], check_exact=True)


def test_the_guides_error_lines_are_the_readers(real_raw: dict[str, Path],
                                               tmp_path: Path) -> None:
    bag = real_raw["ros1"] / "train" / "06_05" / "02.bag"
    topics = dict(FRANKA.topics, F_y=("/franka_state_controller/F_ext", "wrench.force.w"))
    with pytest.raises(BagDataError) as bad_field:
        read_bag_trial(bag, "06_05/02", topic_layout(PAPER_FEATURES, topics), 0.05,
                       "ros2_humble")
    # a gap: the reference force's messages of 60 ms left out
    tables = csv_trial_tables(real_raw["csv"] / "train" / "06_05" / "02", PAPER_FEATURES,
                              FRANKA.topics, FRANKA_TYPES)
    start = int(tables[2].stamp_ns[0]) + 40_000_000
    keep = (tables[2].stamp_ns < start) | (tables[2].stamp_ns > start + 60_000_000)
    tables[2] = replace(tables[2], stamp_ns=tables[2].stamp_ns[keep],
                        receive_ns=tables[2].receive_ns[keep], seq=tables[2].seq[keep],
                        values={k: v[keep] for k, v in tables[2].values.items()})
    gap = write_bag(tmp_path / "02.bag", tables, "ros1")
    with pytest.raises(BagDataError) as stale:
        read_bag_trial(gap, "06_05/02", topic_layout(PAPER_FEATURES, FRANKA.topics), 0.05,
                       "ros2_humble")
    text = GUIDE.read_text()
    for error in (bad_field.value, stale.value):
        assert f"\n{error}\n" in text


# -- different rates, with jitter: values by hand -------------------------------------------

MS = 1_000_000
BASE = 1_000_000_000  # stamps from 1 s


def ms(*values: float) -> np.ndarray:
    return np.array([BASE + round(v * MS) for v in values], dtype=np.int64)


JITTER_LAYOUT = layout_from_params([
    {"name": "a", "file": "a", "column": "x", "group": "g1", "relative": False, "symbol": "a"},
    {"name": "b", "file": "b", "column": "y", "group": "g2", "relative": False, "symbol": "b"},
    {"name": "q", "file": "q", "column": "q", "group": "g3", "relative": False, "symbol": "q"}])
JITTER_TOPICS = {"a": ("/a", "vector.x"), "b": ("/b", "wrench.force.y"),
                 "q": ("/joints", "position[1]")}


def jitter_tables(**changes: tuple[np.ndarray, np.ndarray]) -> list[TopicTable]:
    """The reference /a at about 100 Hz, /b at about 65 Hz from before it, /joints at about
    250 Hz from after its first row; each jittered by hand. ``changes``: topic key ->
    (stamps in ms, values) replacing its own."""
    topics = {
        "a": ("/a", "geometry_msgs/msg/Vector3Stamped", "vector.x",
              ms(10, 20.4, 29.8, 40.1, 50), np.array([1.0, 2, 3, 4, 5])),
        "b": ("/b", "geometry_msgs/msg/WrenchStamped", "wrench.force.y",
              ms(3, 18, 33.5, 47), np.array([10.0, 20, 30, 40])),
        "q": ("/joints", "sensor_msgs/msg/JointState", "position[1]",
              ms(21, 24, 29.9, 33, 37, 41, 45, 49.5, 53), 100.0 + np.arange(9))}
    tables = []
    for key, (topic, msgtype, field, stamps, values) in topics.items():
        stamps, values = changes.get(key, (stamps, values))
        # received 0.3 ms after, in the order given (a header stamp may go backwards)
        tables.append(TopicTable(topic, msgtype, stamps, np.sort(stamps) + 300_000,
                                 np.arange(len(stamps), dtype=np.int64) + 50,
                                 {field: values}))
    return tables


def read_jitter(tmp_path: Path, tables: list[TopicTable], fmt: str = "mcap",
                topics: dict | None = None, max_age_s: float = 0.02):
    path = write_bag(tmp_path / ("j.bag" if fmt == "ros1" else "j"), tables, fmt)
    trial, _ = read_bag_trial(path, "01_01/01", topic_layout(JITTER_LAYOUT,
                                                             topics or JITTER_TOPICS),
                              max_age_s, "ros2_humble")
    return trial


@pytest.mark.parametrize("fmt", ["ros1", "mcap"])
def test_topics_at_their_own_rates_align_as_computed_by_hand(tmp_path: Path, fmt: str) -> None:
    trial = read_jitter(tmp_path, jitter_tables(), fmt)
    # row 0 (10 ms) is left out: /joints has no sample before the next reference stamp (20.4)
    assert trial.stamp_ns.tolist() == ms(20.4, 29.8, 40.1, 50).tolist()
    # each other topic: its latest sample stamped before the next reference stamp (the last
    # row: before 50 + max_age = 70 ms)
    #   /b:      < 29.8 -> 18 ms (20); < 40.1 -> 33.5 (30); < 50 -> 47 (40); < 70 -> 47 (40)
    #   /joints: < 29.8 -> 24 ms (101); < 40.1 -> 37 (104); < 50 -> 49.5 (107); < 70 -> 53 (108)
    assert trial.features.tolist() == [[2, 20, 101], [3, 30, 104], [4, 40, 107], [5, 40, 108]]
    assert trial.line_numbers["/b"].tolist() == [2, 3, 4, 4]  # the message numbers taken
    assert trial.seq.tolist() == ([51, 52, 53, 54] if fmt == "ros1" else [1, 2, 3, 4])


# -- each bad bag: one line -----------------------------------------------------------------

def one_line(error: pytest.ExceptionInfo[BagDataError]) -> str:
    text = str(error.value)
    assert "\n" not in text
    return text


WHERE = "trial 01_01/01, bag j"
BAD_TOPICS = [
    ("missing topic", {"b": ("/c", "wrench.force.y")},
     f"{WHERE}, topic /c: topic is missing (the bag has /a, /b, /joints)"),
    ("bad field path", {"b": ("/b", "wrench.force.w")},
     f"{WHERE}, topic /b, field 'wrench.force.w': field path 'wrench.force.w' does not exist in "
     "geometry_msgs/msg/WrenchStamped: geometry_msgs/msg/Vector3 has x, y, z"),
    ("array without index", {"q": ("/joints", "position")},
     f"{WHERE}, topic /joints, field 'position': field path 'position': position is an array; "
     "name one element, e.g. position[0]"),
    ("path ends on a message", {"b": ("/b", "wrench.force")},
     f"{WHERE}, topic /b, field 'wrench.force': field path 'wrench.force' ends on a "
     "geometry_msgs/msg/Vector3 message, not a number"),
    ("element missing", {"q": ("/joints", "position[4]")},
     f"{WHERE}, topic /joints, field 'position[4]', stamp {ms(21)[0]}: array element is "
     "missing from this message"),
]


@pytest.mark.parametrize(("case", "topics", "line"), BAD_TOPICS, ids=[c[0] for c in BAD_TOPICS])
def test_a_bad_mapping_is_one_line(tmp_path: Path, case: str, topics: dict, line: str) -> None:
    with pytest.raises(BagDataError) as error:
        read_jitter(tmp_path, jitter_tables(), topics={**JITTER_TOPICS, **topics})
    assert one_line(error) == line


BAD_VALUES = [
    ("stamps backwards", {"b": (ms(3, 18, 17, 47), np.array([10.0, 20, 30, 40]))},
     f"{WHERE}, topic /b, stamp {ms(17)[0]}: header timestamp goes backwards ({ms(17)[0]} "
     f"after {ms(18)[0]})"),
    ("gap longer than max age", {"b": (ms(3, 18), np.array([10.0, 20]))},
     f"{WHERE}, topic /b, stamp {ms(40.1)[0]}: the topic's latest sample is 0.0221 s old "
     f"(stamped {ms(18)[0]}), more than dataset.bag.max_age_s = 0.02: a gap in the topic"),
    ("NaN", {"b": (ms(3, 18, 33.5, 47), np.array([10.0, np.nan, 30, 40]))},
     f"{WHERE}, topic /b, field 'wrench.force.y', stamp {ms(18)[0]}: NaN or infinite value "
     "'nan' (expected a finite number)"),
]


@pytest.mark.parametrize(("case", "changes", "line"), BAD_VALUES, ids=[c[0] for c in BAD_VALUES])
def test_bad_messages_are_one_line(tmp_path: Path, case: str, changes: dict, line: str) -> None:
    with pytest.raises(BagDataError) as error:
        read_jitter(tmp_path, jitter_tables(**changes))
    assert one_line(error) == line


def test_a_type_without_header_is_one_line(tmp_path: Path) -> None:
    tables = jitter_tables()
    tables[1] = replace(tables[1], msgtype="geometry_msgs/msg/Wrench",
                        values={"force.y": tables[1].values["wrench.force.y"]})
    with pytest.raises(BagDataError) as error:
        read_jitter(tmp_path, tables, topics={**JITTER_TOPICS, "b": ("/b", "force.y")})
    assert one_line(error) == (f"{WHERE}, topic /b: message type geometry_msgs/msg/Wrench has no "
                               "std_msgs/Header: rows are aligned on header stamps, so map a "
                               "stamped type")


def test_an_unknown_message_type_is_one_line(tmp_path: Path) -> None:
    """A ROS 2 bag without its message definitions (as older rosbag2 versions wrote them)
    whose type the type store lacks."""
    path = write_bag(tmp_path / "j", jitter_tables(), "sqlite3")
    with sqlite3.connect(next(path.glob("*.db3"))) as database:
        database.execute("DELETE FROM message_definitions")
        database.execute("UPDATE topics SET type = 'my_msgs/msg/Joints' WHERE name = '/joints'")
    metadata = path / "metadata.yaml"
    metadata.write_text(metadata.read_text().replace("sensor_msgs/msg/JointState",
                                                     "my_msgs/msg/Joints"))
    with pytest.raises(BagDataError) as error:
        read_bag_trial(path, "01_01/01", topic_layout(JITTER_LAYOUT, JITTER_TOPICS), 0.02,
                       "ros2_humble")
    assert one_line(error) == (f"{WHERE}, topic /joints: unknown message type my_msgs/msg/Joints "
                               "(the bag has no definition of it and dataset.bag.typestore none)")


@pytest.mark.parametrize("fmt", ["ros1", "mcap"])
def test_a_truncated_bag_is_one_line(tmp_path: Path, fmt: str) -> None:
    path = write_bag(tmp_path / ("j.bag" if fmt == "ros1" else "j"), jitter_tables(), fmt)
    file = path if path.is_file() else next(path.glob("*.mcap"))
    file.write_bytes(file.read_bytes()[: file.stat().st_size // 2])
    with pytest.raises(BagDataError) as error:
        read_bag_trial(path, "01_01/01", topic_layout(JITTER_LAYOUT, JITTER_TOPICS), 0.02,
                       "ros2_humble")
    assert one_line(error).startswith(f"trial 01_01/01, bag {path.name}: cannot be read as a "
                                      "ROS bag (truncated or corrupt?): ")


def test_an_implausible_value_names_bag_topic_field_stamp(real_raw: dict[str, Path],
                                                          tmp_path: Path) -> None:
    """ingest's plausibility check, located in the bag; nothing is returned or written."""
    tables = csv_trial_tables(real_raw["csv"] / "train" / "06_05" / "02", PAPER_FEATURES,
                              FRANKA.topics, FRANKA_TYPES)
    forces = dict(tables[1].values)
    forces["wrench.force.y"] = forces["wrench.force.y"].copy()
    forces["wrench.force.y"][100] = 1e12
    tables[1] = replace(tables[1], values=forces)
    raw = tmp_path / "raw"  # the train trial with the wild value, the test trial as it is
    write_bag(raw / "train" / "06_05" / "02.bag", tables, "ros1")
    shutil.copytree(real_raw["ros1"] / "test", raw / "test")
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(BagDataError) as error:
        ingest(raw, real_raw["csv"].parent / "descriptions.csv", layout=PAPER_FEATURES,
               source=bag_source(), **OPTIONS)
    assert one_line(error).startswith(
        f"trial 06_05/02, bag 02.bag, topic /franka_state_controller/F_ext, field "
        f"'wrench.force.y', stamp {tables[1].stamp_ns[100]}: implausible F_y value 1000000000000.0")
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


# -- the config -----------------------------------------------------------------------------

SMOKE_BAGS = compose_params(PROJECT_ROOT / "conf", ["dataset=smoke_bags"])


@pytest.mark.parametrize(("change", "message"), [
    (lambda d: d.pop("bag"), "dataset.bag is where a bag dataset's features are (dataset.source: "
     "bag) and only there; dataset.source is 'bag' and dataset.bag absent"),
    (lambda d: d.pop("source"), "dataset.bag is where a bag dataset's features are (dataset."
     "source: bag) and only there; dataset.source is 'csv' and dataset.bag set"),
    (lambda d: d["bag"]["topics"].pop("u_z"), "dataset.bag.topics must name each of dataset."
     "features' names once: missing ['u_z'], unknown []"),
    (lambda d: d["bag"]["topics"].update(u_z={"topic": "f_ref", "field": "vector.z"}),
     "dataset.bag.topics.u_z must be {topic: /a/topic, field: a.field.path} (a topic name "
     "starting with /), got {'topic': 'f_ref', 'field': 'vector.z'}"),
    (lambda d: d["bag"].update(typestore="ros3"), "dataset.bag.typestore must be one of "),
    (lambda d: d["bag"].update(max_age_s=0), "dataset.bag.max_age_s must be a number > 0"),
])
def test_a_wrong_bag_config_is_one_line(change, message: str) -> None:
    raw = copy.deepcopy(SMOKE_BAGS)
    change(raw["dataset"])
    with pytest.raises(ConfigError) as error:
        read_params(raw)
    assert str(error.value).startswith(message)


def test_two_features_reading_one_field_are_refused() -> None:
    topics = dict(FRANKA.topics, p_y=FRANKA.topics["p_x"])
    with pytest.raises(ConfigError, match=r"dataset.features: 'p_y' reads pose.position.x of "
                       r"/cartesian_pose, as 'p_x' does"):
        topic_layout(PAPER_FEATURES, topics)


def test_trials_cut_from_one_bag_by_the_descriptions_windows(real_raw: dict[str, Path],
                                                            tmp_path: Path) -> None:
    """Both real trials recorded in one session bag, each cut by its window in seconds after
    the bag's first reference stamp: the CSV rows again."""
    parts = {trial: csv_trial_tables(real_raw["csv"] / side / trial, PAPER_FEATURES,
                                     FRANKA.topics, FRANKA_TYPES)
             for side, trial in REAL_TRIALS.items()}
    order = sorted(parts, key=lambda t: parts[t][0].stamp_ns[0])
    session = []
    for topic in range(3):
        tables = [parts[trial][topic] for trial in order]
        session.append(replace(tables[0], **{key: np.concatenate([getattr(t, key) for t in tables])
                                             for key in ("stamp_ns", "receive_ns", "seq")},
                               values={k: np.concatenate([t.values[k] for t in tables])
                                       for k in tables[0].values}))
    raw = tmp_path / "raw"
    write_bag(raw / "train" / "06_05" / "session.bag", session, "ros1")
    shutil.copytree(raw / "train", raw / "test")
    origin = int(session[0].stamp_ns[0])
    lines = ["Folder name;Object;Bag;Start (s);End (s)"]
    for trial, tables in parts.items():
        start, end = ((int(s) - origin) / 1e9 for s in tables[0].stamp_ns[[0, -1]])
        window = f"{max(start - 1e-3, 0):.6f};{end + 1e-3:.6f}".replace(".", ",")
        lines.append(f"{trial};{'zucchini' if trial == '06_05/02' else 'potato'};"
                     f"06_05/session.bag;{window}")
    descriptions = tmp_path / "descriptions.csv"
    descriptions.write_text("\r\n".join(lines) + "\r\n")
    options = {"objects": ["zucchini", "potato"], "unknown_object_fold": "zucchini",
               "generalization_split": None}
    csv = ingest(real_raw["csv"], descriptions, layout=PAPER_FEATURES, **options)
    source = BagSource(PAPER_FEATURES, FRANKA.topics, FRANKA.max_age_s, FRANKA.typestore,
                       "windows", descriptions)
    bags = ingest(raw, descriptions, layout=PAPER_FEATURES, source=source, **options)
    pd.testing.assert_frame_equal(bags.rows, csv.rows, check_exact=True)
    assert bags.trials["folders"].tolist() == ["train,test", "train,test"]
    assert bags.trials["sha256"].nunique() == 2  # the bag's digest and each window


def test_the_read_speed_benchmark_runs_its_four_readers(real_data: Path) -> None:
    """``kinodyn benchmark --bags`` on a short trial, once (docs/performance.md has its numbers
    on the median trial)."""
    from kinodyn.tools.bag_benchmark import bag_benchmark

    trial = real_data / "cutting_datasets" / "test" / "06_05" / "01"
    results = bag_benchmark(real_data / "cutting_datasets", 1, trial)
    assert [r["reader"] for r in results] == ["csv", "ros1", "sqlite3", "mcap"]
    assert all(r["rows"] == 860 and r["rows_per_s"] > 0 for r in results)


def test_predict_takes_the_runs_bag_settings_or_a_topics_file(tmp_path: Path) -> None:
    """``kinodyn predict --bag``'s topics: the run's dataset.bag, else --topics FILE, else a
    one-line refusal."""
    from types import SimpleNamespace

    from kinodyn.online.cli import bag_settings

    def run(bag: BagParams | None) -> SimpleNamespace:
        params = SimpleNamespace(dataset=SimpleNamespace(bag=bag))
        return SimpleNamespace(trained=SimpleNamespace(params=params), layout=PAPER_FEATURES)

    assert bag_settings(run(FRANKA), None) is FRANKA  # type: ignore[arg-type]
    topics = tmp_path / "topics.yaml"
    topics.write_text(yaml.safe_dump(guide_bag_section()["bag"]))
    assert bag_settings(run(None), topics) == FRANKA  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"^--bag: the run's dataset reads CSV trial folders"):
        bag_settings(run(None), None)  # type: ignore[arg-type]
    partial = guide_bag_section()["bag"]
    partial["topics"].pop("u_z")
    topics.write_text(yaml.safe_dump(partial))
    with pytest.raises(ConfigError, match=r"^--bag: the topics must map each of the run's"):
        bag_settings(run(None), topics)  # type: ignore[arg-type]


def test_the_ingest_stage_writes_nothing_from_a_bad_bag(real_raw: dict[str, Path],
                                                        tmp_path: Path) -> None:
    """stages.ingest on a bag dataset whose test bag is truncated: the one line, no output."""
    from stages.ingest import main

    raw = tmp_path / "raw"
    shutil.copytree(real_raw["ros1"], raw)
    bad = raw / "test" / "06_05" / "01.bag"
    bad.write_bytes(bad.read_bytes()[:1000])
    composed = {k: v for k, v in copy.deepcopy(SMOKE_BAGS).items()
                if k not in ("models", "trust", "aggregate")}  # of splits this data has not
    composed["dataset"].update(raw_dir=str(raw), objects=[], unknown_object_fold=None,
                               generalization_split=None,
                               descriptions=str(real_raw["csv"].parent / "descriptions.csv"))
    composed["dataset"]["bag"].update(topics={n: {"topic": t, "field": f} for n, (t, f)
                                              in FRANKA.topics.items()})
    out = tmp_path / "interim"
    with pytest.raises(BagDataError) as error:
        main(read_params(composed), out / "rows.parquet", out / "trials.parquet",
             out / "splits.json")
    assert one_line(error).startswith("trial 06_05/01, bag 01.bag: cannot be read as a ROS bag")
    assert not out.exists()
