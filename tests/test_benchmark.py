"""The benchmark's arithmetic (its timings are measurements, never asserted)."""

from __future__ import annotations

from kinodyn.learn.models import EventNetCLSTM
from kinodyn.tools.benchmark import markdown
from kinodyn.tools.measure import convlstm_forward_macs


def test_convlstm_macs_by_hand() -> None:
    # per layer, 90 positions x kernel 5: the first step applies 3 gates of 32 channels to the
    # input channels, the two later steps 4 gates to input + hidden channels
    # layer 0: 3*96*450 + 2 * 35*128*450 = 129_600 + 4_032_000
    # layers 1, 2: 32*96*450 + 2 * 64*128*450 = 1_382_400 + 7_372_800 each
    assert convlstm_forward_macs(EventNetCLSTM(), 3) == 21_672_000
    assert convlstm_forward_macs(EventNetCLSTM(n_features=1, block_size=1), 1) == (
        3 * 96 * 5 + 2 * 32 * 96 * 5)


def test_markdown_marks_missed_targets() -> None:
    rows = [{"measurement": "a", "value": 2.0, "unit": "s", "reference": 1.0,
             "reference_kind": "at most", "ratio": 2.0, "met": False, "note": "n"},
            {"measurement": "b", "value": 3.0, "unit": "s", "reference": None,
             "reference_kind": "", "ratio": None, "met": None, "note": ""}]
    assert markdown(rows).splitlines()[2:] == ["| a | 2 s | at most 1 | 2.00 | **no** | n |",
                                               "| b | 3 s |  |  |  |  |"]
