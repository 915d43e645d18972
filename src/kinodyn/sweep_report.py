"""``python -m kinodyn.sweep_report``: runs :mod:`kinodyn.tools.sweep_report` (the sweep report
from DVC experiments)."""

from kinodyn.tools.sweep_report import main

if __name__ == "__main__":
    raise SystemExit(main())
