"""Subcommands of the ``slip-monitor`` command line, one module each.

Each module has ``register(subparsers)`` that adds its parser and sets
``func`` to a callable taking the parsed arguments and returning an exit code.
Beside them, :mod:`.processes` starts and stops the package's nodes as child
processes, for the commands that run them, the benchmarks and the tests.
"""
