"""CLI subcommands, one module each.

A module here defines ``NAME`` (the subcommand, e.g. ``"validate"``), ``HELP`` (one line),
``add_arguments(parser)`` and ``main(args) -> int`` (the exit code). ``h2r_bt.cli`` discovers
them; adding a command touches no other file. Errors meant for the user are raised as
:class:`h2r_bt.errors.H2RError` and printed by the CLI in one line each, exit code 2.
"""
