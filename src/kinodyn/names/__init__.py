"""The names everything shares: feature layouts, colormaps, network architectures, explanation
methods and training protocols. A leaf: it imports nothing of the project but
:mod:`kinodyn.errors`, so the params' checks, the stages and the library all read one registry.
"""
