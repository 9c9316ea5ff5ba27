"""Exceptions raised by pendulum."""

__all__ = ["PendulumError", "SimulationError"]


class PendulumError(Exception):
    """Base class of the errors pendulum raises on purpose (besides ValueError for bad input)."""


class SimulationError(PendulumError):
    """An integration failed (solver error or non-finite state); the message names the time reached."""

    def __init__(self, message: str, t_reached: float | None = None) -> None:
        super().__init__(message)
        self.t_reached = t_reached
