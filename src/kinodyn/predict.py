"""``python -m kinodyn.predict``: runs :mod:`kinodyn.online.cli`."""

from kinodyn.online.cli import main

if __name__ == "__main__":
    main()
