"""CLI commands; one module per command, each with ``add_parser`` and ``run``.

Shared options and output helpers live in :mod:`teamgames.commands._common`.
"""
