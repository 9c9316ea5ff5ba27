"""Subcommands of the ``pendulum`` command line, one module each (see :mod:`pendulum.cli`)."""
