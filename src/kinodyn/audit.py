"""``python -m kinodyn.audit``: runs :mod:`kinodyn.tools.audit` (checks a report's record)."""

from kinodyn.tools.audit import main

if __name__ == "__main__":
    raise SystemExit(main())
