"""Kinodynamic images: interpretable outcome prediction for contact-rich manipulation.

The one-call loader for notebooks is :func:`kinodyn.load_split`.
"""

from kinodyn.dataset import SplitData, load_split

__all__ = ["SplitData", "load_split"]
__version__ = "0.1.0"
