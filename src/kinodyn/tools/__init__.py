"""Developer tools, not stages: ``kinodyn <subcommand>`` (:mod:`kinodyn.cli`) runs them."""
