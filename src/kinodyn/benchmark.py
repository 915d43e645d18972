"""``python -m kinodyn.benchmark``, kept under its old name: runs :mod:`kinodyn.tools.benchmark`."""

from kinodyn.tools.benchmark import main

if __name__ == "__main__":
    main()
