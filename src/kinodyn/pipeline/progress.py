"""Progress of long work: a live bar in a terminal (tqdm), one log line per finished unit
elsewhere (CI, a ``dvc repro`` log), each with what is done, the elapsed time and the time
left at the rate so far."""

from __future__ import annotations

import logging
import sys
import time
from types import TracebackType

from tqdm import tqdm


class Progress:
    """``total`` units of ``what`` (e.g. ``"train c1-s0, c1-s1: epoch"``); call :meth:`done`
    after each finished unit. Use as a context manager (the bar is closed on exit)."""

    def __init__(self, what: str, total: int, logger: logging.Logger,
                 interactive: bool | None = None) -> None:
        self.what, self.total, self.logger = what, total, logger
        self.count, self.started = 0, time.perf_counter()
        live = sys.stderr.isatty() if interactive is None else interactive
        self.bar = tqdm(total=total, desc=what, leave=False, file=sys.stderr) if live else None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 trace: TracebackType | None) -> None:
        if self.bar is not None:
            self.bar.close()

    def done(self, note: str = "") -> None:
        """One more unit finished; ``note`` (e.g. its loss) goes on its line."""
        self.count += 1
        if self.bar is not None:
            self.bar.set_postfix_str(note, refresh=False)
            self.bar.update(1)
            return
        elapsed = time.perf_counter() - self.started
        left = elapsed / self.count * (self.total - self.count)
        self.logger.info("%s %d/%d%s (%.0f s, about %.0f s left)", self.what, self.count,
                         self.total, f" {note}" if note else "", elapsed, left)
