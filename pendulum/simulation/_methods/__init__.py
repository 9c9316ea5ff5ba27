"""The integration methods, one object each, and the one default of every entry point.

:data:`METHODS` maps each ``method=`` string to its :class:`Method`: what it is, whether it is
adaptive, batched, needs a compiler, how it locates the track event and whether its metrics are
grid-free.  Adding a method is one module with one :class:`Method` plus one entry here.

The default of :func:`pendulum.simulate`, :func:`pendulum.simulate_batch`, the studies, the gain
search and every command is :func:`default_method`: ``"auto"`` where a C compiler is found, else
``"cvodes"`` (with a warning that says why).
"""

from __future__ import annotations

import warnings

from pendulum.errors import InputError
from pendulum.simulation._adaptive import _available_compiler
from pendulum.simulation._methods._base import (
    DEFAULT_ATOL,
    DEFAULT_DT,
    DEFAULT_MAX_STEPS,
    DEFAULT_RTOL,
    Method,
    Outcome,
    Runs,
    Settings,
)
from pendulum.simulation._methods.adaptive import AUTO, BDF, DOP853, DOPRI5
from pendulum.simulation._methods.cvodes import CVODES
from pendulum.simulation._methods.rk4 import RK4, RK4_NUMPY

__all__ = [
    "DEFAULT_ATOL",
    "DEFAULT_DT",
    "DEFAULT_MAX_STEPS",
    "DEFAULT_METHOD",
    "DEFAULT_RTOL",
    "FALLBACK_METHOD",
    "METHODS",
    "Method",
    "Outcome",
    "Runs",
    "Settings",
    "default_method",
    "method_named",
]

#: Every method by its ``method=`` name.
METHODS: dict[str, Method] = {m.name: m for m in (AUTO, DOP853, DOPRI5, BDF, CVODES, RK4, RK4_NUMPY)}

#: The default method where a C compiler is found, and the one used where none is.
DEFAULT_METHOD, FALLBACK_METHOD = "auto", "cvodes"

# Names of earlier releases, and what they are now.
_RENAMED = {"compiled": "rk4", "numpy": "rk4-numpy"}


def method_named(name: str, option: str = "method") -> Method:
    """The :class:`Method` called ``name``; an InputError naming ``option`` and the choices if there is none.

    Examples
    --------
    >>> method_named("dop853").adaptive, method_named("rk4").adaptive
    (True, False)
    """
    if isinstance(name, Method):
        return name
    if isinstance(name, str) and name in METHODS:
        return METHODS[name]
    if isinstance(name, str) and name in _RENAMED:
        raise InputError(f"{option}={name!r} is now called {_RENAMED[name]!r}")
    raise InputError(f"unknown {option} {name!r}; expected one of {', '.join(METHODS)}")


def default_method(warn: bool = True) -> Method:
    """The default method: :data:`DEFAULT_METHOD` where a C compiler is found, else :data:`FALLBACK_METHOD`.

    Parameters
    ----------
    warn : bool
        Warn (RuntimeWarning) when the fallback is used, saying why.

    Examples
    --------
    >>> default_method().name in (DEFAULT_METHOD, FALLBACK_METHOD)
    True
    """
    if _available_compiler() is not None:
        return METHODS[DEFAULT_METHOD]
    if warn:
        warnings.warn(
            f"pendulum: no C compiler (gcc or cc) found, so the default method is {FALLBACK_METHOD!r} instead of "
            f"{DEFAULT_METHOD!r} (slower; install gcc, e.g. with `make install`, to get {DEFAULT_METHOD!r})",
            RuntimeWarning,
            stacklevel=3,
        )
    return METHODS[FALLBACK_METHOD]
