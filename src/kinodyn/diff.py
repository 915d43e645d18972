"""``python -m kinodyn.diff``, kept under its old name: runs :mod:`kinodyn.tools.diff`."""

from kinodyn.tools.diff import main

if __name__ == "__main__":
    main()
