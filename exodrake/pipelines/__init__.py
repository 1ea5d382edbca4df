"""One module per ``exodrake`` subcommand: ``add_arguments(parser)`` and
``run_from_args(args) -> int``, each with a straight-line ``run(...)``."""
