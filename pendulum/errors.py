"""Exceptions raised by pendulum.

- :class:`InputError` (a ValueError): bad input, named by the option or argument the user gave; the
  command line prints it in one line and exits 2. :class:`InputTypeError` is the same for an argument
  of the wrong type (also a TypeError).
- :class:`PendulumError` and its subclasses (:class:`SimulationError`): a computation that could not be
  done, although its input was valid; exit 1.
- Anything else is a bug in pendulum: the command line says so, exits 1, and ``--traceback`` shows it.
"""

__all__ = ["InputError", "InputTypeError", "PendulumError", "SimulationError"]


class InputError(ValueError):
    """Bad input: the message names the argument or option and what is wrong with it."""


class InputTypeError(InputError, TypeError):
    """An argument of the wrong type (an :class:`InputError` that is also a TypeError)."""


class PendulumError(Exception):
    """Base class of the errors pendulum raises on purpose about a computation (not about bad input)."""


class SimulationError(PendulumError):
    """An integration failed (solver error or non-finite state); the message names the time reached."""

    def __init__(self, message: str, t_reached: float | None = None) -> None:
        super().__init__(message)
        self.t_reached = t_reached
