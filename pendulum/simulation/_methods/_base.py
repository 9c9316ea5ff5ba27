"""What every integration method is given and returns: :class:`Runs`, :class:`Settings`, :class:`Outcome`, and
the :class:`Method` they pass through."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from typing import ClassVar

import numpy as np

from pendulum._validate import real_number
from pendulum.errors import InputError
from pendulum.model import ClosedLoop
from pendulum.simulation._limits import check_max_steps, tolerance_problems

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_DT",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_RTOL",
    "Method",
    "Outcome",
    "Runs",
    "Settings",
    "positive",
]

#: The default tolerances of every adaptive method, single runs and batches (SciPy's meaning).  The loosest
#: of the half-decade grid 1e-6, 5e-7, 2e-7, 1e-7, 5e-8, ... at which the default method's final states of
#: the benchmark's sweep (10,000 starts [0.01, theta0, 0, 0], 10 s; bench/batch.py) meet its accuracy bar
#: against DOP853 at 1e-12, median <= 1e-6 and 99th percentile <= 1e-4: at 5e-8 9.5e-5 (at 1e-7 1.0e-4).
DEFAULT_RTOL = DEFAULT_ATOL = 5e-8
#: The default step limit of an adaptive run (accepted and rejected steps; CVODES: between two outputs).
DEFAULT_MAX_STEPS = 100_000
#: The default step of fixed-step RK4, s.
DEFAULT_DT = 1e-3


@dataclass(eq=False, slots=True)  # not frozen: that costs 4 us per run of simulate, a tenth of its Python
class Runs:
    """``batch`` runs of one closed loop, validated: what a method integrates (read, never changed).

    Rows of ``x0``, ``gains``, ``plants`` and ``x_ref`` are per run, or one row shared by all runs.
    The outputs are at ``t_out`` (after t = 0); ``runaway`` and ``x_max`` are ``math.inf`` for none.
    """

    loop: ClosedLoop
    x0: np.ndarray  # (B or 1, 4)
    gains: np.ndarray  # (B or 1, k)
    plants: np.ndarray  # (B or 1, 6)
    x_ref: np.ndarray  # (B or 1,)
    t_out: np.ndarray  # (n_out,), increasing, the last is t_final
    batch: int
    runaway: float = math.inf
    x_max: float = math.inf
    threads: int = 1
    single: bool = False  # a run of pendulum.simulate (not a batch of one)

    @property
    def t_final(self) -> float:
        return float(self.t_out[-1])

    def row(self, name: str, i: int) -> np.ndarray:
        """Row ``i`` of ``x0``, ``gains``, ``plants`` or ``x_ref`` (the shared row if there is one)."""
        rows = getattr(self, name)
        return rows[0 if rows.shape[0] == 1 else i]


@dataclass(frozen=True, slots=True)
class Settings:
    """A method's options, validated and with its defaults filled in (None: the method has no such option)."""

    rtol: float | None = None
    atol: float | None = None
    max_steps: int | None = None
    dt: float | None = None


@dataclass(eq=False, slots=True)
class Outcome:
    """How each run of a :class:`Runs` ended (the states are in the caller's ``out``).

    ``code`` holds a stop code per run (see :mod:`pendulum.simulation._status`); ``t_reached`` where it
    stopped; ``final`` its state there; ``stats`` the solver's counts per run (``nsteps``, ``nfevals``,
    ``netfails``, and ``njevals`` where Jacobians are used); ``h`` the fixed step (RK4) or NaN;
    ``detail`` per-run solver messages (CVODES) or None.

    Each is a sequence over the runs: arrays for a batch; for the single run of :func:`pendulum.simulate`
    (``Runs.single``) a method may give tuples of one Python value each (``final``: a tuple of one tuple of
    floats), which that run reads in microseconds where arrays cost tens; :meth:`as_arrays` makes arrays of them.
    """

    code: np.ndarray
    t_reached: np.ndarray
    final: np.ndarray
    stats: dict[str, np.ndarray] = field(default_factory=dict)
    h: float = math.nan
    detail: list[str | None] | None = None

    def as_arrays(self) -> Outcome:
        """The outcome with ``code``, ``t_reached``, ``final`` and ``stats`` as arrays (B,) and (B, 4)."""
        return Outcome(
            code=np.asarray(self.code), t_reached=np.asarray(self.t_reached, dtype=float),
            final=np.asarray(self.final, dtype=float), stats={k: np.asarray(v) for k, v in self.stats.items()},
            h=self.h, detail=self.detail,
        )  # fmt: skip


@lru_cache(maxsize=64, typed=True)  # (typed: 1 and 1.0 and True are different inputs)
def _validated(method: Method, owner: str, rtol, atol, max_steps, dt) -> Settings:
    return method._settings(owner, rtol=rtol, atol=atol, max_steps=max_steps, dt=dt)


def positive(owner: str, name: str, value) -> float:
    """``value`` as a positive finite float, else an InputError naming ``name`` (of ``owner``)."""
    value = real_number(owner, name, value)
    if not value > 0:
        raise InputError(f"{name} must be positive, got {value!r}")
    return value


class Method:
    """One integration method: its name, what it can do, and how it integrates :class:`Runs`.

    A method is one object in :data:`pendulum.simulation.METHODS`; :func:`pendulum.simulate` and
    :func:`pendulum.simulate_batch` validate their input, pick the method, call :meth:`integrate` and
    wrap its :class:`Outcome`.  Subclasses set the class attributes and implement :meth:`integrate`.

    Attributes
    ----------
    name : str
        The ``method=`` string.
    summary : str
        One line for tables and messages.
    adaptive : bool
        Error control by ``rtol``/``atol`` (else a fixed step ``dt``).
    batched : bool
        Integrates many runs in one call of compiled code (else one after the other).
    events : str
        How the track crossing is located.
    needs_compiler : bool
        Needs a C compiler (``make install`` checks for gcc).
    grid_free_metrics : bool
        Metrics from the accepted steps and the dense output (:meth:`samples`), whatever the output grid;
        else from the output grid (the result says so).

    Examples
    --------
    >>> from pendulum.simulation import METHODS
    >>> [name for name, method in METHODS.items() if not method.needs_compiler]
    ['cvodes', 'rk4', 'rk4-numpy']
    >>> METHODS["bdf"].adaptive, METHODS["bdf"].batched, METHODS["rk4"].grid_free_metrics
    (True, True, False)
    """

    name: ClassVar[str]
    summary: ClassVar[str]
    adaptive: ClassVar[bool]
    batched: ClassVar[bool]
    events: ClassVar[str]
    needs_compiler: ClassVar[bool]
    grid_free_metrics: ClassVar[bool] = False
    implicit: ClassVar[bool] = False

    def __repr__(self) -> str:
        return f"<method {self.name!r}: {self.summary}>"

    def settings(self, owner: str, *, rtol=None, atol=None, max_steps=None, dt=None) -> Settings:
        """The validated options, defaults filled in; an option the method would ignore is an InputError."""
        try:  # the settings last validated, by the exact values and types given (an error is not remembered)
            return _validated(self, owner, rtol, atol, max_steps, dt)
        except TypeError:  # an unhashable value: validate it (and say what is wrong with it)
            return self._settings(owner, rtol=rtol, atol=atol, max_steps=max_steps, dt=dt)

    def _settings(self, owner: str, *, rtol=None, atol=None, max_steps=None, dt=None) -> Settings:
        if self.adaptive and dt is None:
            return Settings(
                rtol=DEFAULT_RTOL if rtol is None else positive(owner, "rtol", rtol),
                atol=DEFAULT_ATOL if atol is None else positive(owner, "atol", atol),
                max_steps=DEFAULT_MAX_STEPS if max_steps is None else check_max_steps(max_steps, owner),
            )
        if not self.adaptive and rtol is None and atol is None and max_steps is None:
            return Settings(dt=DEFAULT_DT if dt is None else positive(owner, "dt", dt))
        given = {"rtol": rtol, "atol": atol, "max_steps": max_steps, "dt": dt}
        ignored = [n for n, v in given.items() if v is not None and n not in self.option_names()]
        which = "fixed-step method='rk4' only" if "dt" in ignored else "the adaptive methods only"
        raise InputError(
            f"{', '.join(ignored)} {'applies' if len(ignored) == 1 else 'apply'} to {which}; "
            f"method='{self.name}' would ignore {'it' if len(ignored) == 1 else 'them'}"
        )

    def option_names(self) -> tuple[str, ...]:
        return ("rtol", "atol", "max_steps") if self.adaptive else ("dt",)

    def accuracy_problems(self, runs: Runs, settings: Settings) -> tuple[np.ndarray, list[str]]:
        """The runs (B,) made at settings that cannot give a meaningful result, and the messages."""
        problems = tolerance_problems(settings.rtol, settings.atol) if self.adaptive else []
        return (np.ones if problems else np.zeros)(runs.batch, dtype=bool), problems  # (np.full costs 2 us)

    def prepare(self, loop: ClosedLoop) -> None:
        """Build (compile, load) what :meth:`integrate` needs; a CompilerError if it cannot."""

    def integrate(self, runs: Runs, settings: Settings, out: np.ndarray) -> Outcome:
        """Integrate the runs, writing the states at ``runs.t_out`` into ``out`` (B, n_out, 4) (NaN after a
        run stopped)."""
        raise NotImplementedError

    def samples(self, runs: Runs, settings: Settings, i: int) -> tuple[np.ndarray, np.ndarray] | None:
        """Times (n,) and states (n, 4) of run ``i`` at its accepted steps and inside them by the dense
        output, from t = 0 (for metrics that do not depend on the output grid); None if the method has none."""
        return None
