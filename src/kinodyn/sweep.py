"""``python -m kinodyn.sweep``, kept under its old name: runs :mod:`kinodyn.tools.sweep`."""

from kinodyn.tools.sweep import job

if __name__ == "__main__":
    job()
