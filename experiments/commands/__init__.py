"""The subcommands of ``releq``: one module per command, each with ``add_arguments(parser)`` and
``run(args) -> int``.

The modules import only the standard library and :mod:`experiments.commands.common` at module
level, so the whole parser is built without loading Gymnasium, Stable-Baselines3 or torch; the work
of a command (and its heavy imports) happens in ``run``. :data:`experiments.cli.COMMANDS` maps the
command names to these modules.
"""
