"""Adaptive integration of any closed loop in compiled C: DOPRI5, DOP853, BDF, and DOP853 switching to BDF.

The right-hand side is the composed closed loop ``f(x, u(x))``
(:func:`pendulum.model.closed_loop_of`), turned into C by CasADi's code
generator; it is compiled together with the hand-written driver
``pendulum/simulation/adaptive.c`` and its parts ``adaptive_*.c`` beside it
into one shared library, kept in the verified cache of
:mod:`pendulum.simulation._cache` (:func:`~pendulum.simulation.compiled_library`)
and called through ``ctypes``.  One library serves every plant, gain vector,
tolerance and output grid of a law: they are arguments, not constants.  The
method and status codes of the C are generated from :data:`ADAPTIVE_METHODS`
and :data:`RUN_STATUSES`.

The driver (see the comment at the top of ``adaptive.c``) holds the two
explicit methods as Butcher tableaux with one stepping loop and a separate
step-size controller, and SciPy's BDF with its own:

- ``"dopri5"``: Dormand-Prince 5(4) with FSAL and its 4th-order continuous
  extension (Hairer, Norsett and Wanner; SciPy's ``RK45``), PI step control
  with beta = 0.04 as in Hairer's ``dopri5.f``;
- ``"dop853"``: Dormand-Prince 8(5,3) with FSAL and its 7th-order dense
  output (Hairer's ``dop853.f``; SciPy's ``DOP853``), beta = 0;
- ``"bdf"``: SciPy's variable-order BDF (``scipy.integrate.BDF``: orders 1
  to 5, started at order 1 with SciPy's first step, simplified Newton
  iterations with the exact Jacobian CasADi emits, evaluated again only when
  they do not converge, and SciPy's step and order control) from the start to
  the end, with SciPy's dense output (the interpolating polynomial of each
  step); it takes SciPy's steps, to the rounding of the arithmetic;
- ``"auto"``: DOP853 while the run is not stiff, and SciPy's variable-order
  BDF (``scipy.integrate.BDF``, orders 1 to 5, simplified Newton iterations
  with the exact Jacobian CasADi emits, evaluated again only when they do not
  converge) where it is: DOP853 detects stiffness from its own stages as
  ``dop853.f`` does, BDF hands back when ``h ||J||`` is small (LSODA's idea,
  with a Runge-Kutta pair instead of Adams).  Once the pendulum is up, the
  closed loop's fast upright mode (-113 1/s with the paper's gains) limits
  explicit steps by stability, not accuracy; there BDF takes steps of 25 to
  60 ms (case 1 at rtol = atol = 1e-10) for about two evaluations each, where
  DOP853 spends 12 to 15 on a step of at most 50 ms.  BDF runs at a twentieth
  of the tolerances, so that both phases are about as accurate (see adaptive_auto.c).
  Until it first switches, ``"auto"`` takes exactly DOP853's steps.

``rtol`` and ``atol`` mean what they mean in ``scipy.integrate.solve_ivp``
(the error norm is the RMS of ``err / (atol + rtol max(|y|, |y_new|))``), and
the first step is chosen as SciPy chooses it.  Output times are hit by dense
output, never by stepping to them, so the output grid does not change the
steps.  Each run has its own step size; a batch is spread over threads by
OpenMP where the compiler has it (else the runs go one after the other), each
thread stepping four runs in lockstep so that their evaluations overlap in
the processor, and a run's result does not depend on the threads or on the
other runs (a batch gives what single runs give, bit for bit).

A run stops early, with its status (:data:`RUN_STATUSES`), when its state or
derivative becomes non-finite, when ``|x - x_ref|`` or ``|xdot|`` exceeds
``runaway``, after ``max_steps`` steps, when the step falls below SciPy's
floor of 10 units in the last place of t, or when the cart leaves the track
``|x| <= x_max``; its outputs after the time it reached are NaN.  The
crossing of the track's edge is located inside the step by the step's dense
output (Illinois method on ``|x(t)| - x_max``), so an off-track run ends at
the event time, on the edge.  Nothing here raises on a failed run.
"""

from __future__ import annotations

import ctypes
import math
import os
import re
import struct
import threading
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import casadi as ca
import numpy as np

from pendulum._validate import limit
from pendulum.errors import InputError, InputTypeError
from pendulum.model import ClosedLoop
from pendulum.simulation._cache import CompilerError, compiled_library, find_compiler
from pendulum.simulation._limits import check_max_steps

__all__ = [
    "ADAPTIVE_FLAGS",
    "ADAPTIVE_METHODS",
    "RUN_STATUSES",
    "AdaptiveRuns",
    "adaptive_source",
    "integrate_adaptive",
    "openmp_available",
    "track_limit",
]

#: The adaptive methods: Dormand-Prince 5(4) and 8(5,3), both with dense output, SciPy's variable-order BDF, and
#: "auto": DOP853 that switches to BDF where the problem is stiff, and back (see adaptive.c).  A method's
#: position is its code in the C (METHOD_DOPRI5, ...: generated from this tuple).
ADAPTIVE_METHODS = ("dopri5", "dop853", "bdf", "auto")

#: Outcome of a run of :func:`integrate_adaptive`; a status's position is its code in the C (STATUS_OK,
#: STATUS_NON_FINITE, ...: generated from this tuple).
RUN_STATUSES = ("ok", "non-finite", "runaway", "max_steps", "step_too_small", "off-track")

# The arguments of a call of the driver, in the block that pendulum_adaptive_call reads (adaptive.c): the reals,
# then the integers and addresses, 8 bytes each; their indices in the C (ARG_<NAME>) are generated from these.
_CALL_REALS = ("runaway", "x_max", "t0", "rtol", "atol", "safety", "min_factor", "max_factor", "beta")
_CALL_INTS = (
    "method", "n_runs", "x0", "x0_stride", "gains", "gains_stride", "params", "params_stride", "x_ref",
    "x_ref_stride", "t_out", "n_out", "max_steps", "threads", "lanes", "chunk", "out", "status", "stats",
    "t_reached", "final", "trace", "trace_capacity", "trace_samples",
)  # fmt: skip
_CALL_SLOTS = len(_CALL_REALS) + len(_CALL_INTS)

#: Compiler options of the adaptive library, after :data:`~pendulum.simulation.CFLAGS` (plus
#: ``-fopenmp`` where the compiler has OpenMP).  ``-fno-math-errno`` lets the compiler turn the sine
#: and cosine of one angle into one ``sincos`` call; ``-ffp-contract=off`` keeps every run's
#: arithmetic the same in a batch and alone; ``-fvisibility=hidden`` lets it inline the generated
#: functions (no ELF interposition); no ``-ffast-math``: NaN and inf must propagate.
ADAPTIVE_FLAGS: tuple[str, ...] = ("-fno-math-errno", "-ffp-contract=off", "-fvisibility=hidden")

# SciPy's step-size controller: the safety factor and the limits of one change of step.
_SAFETY, _MIN_FACTOR, _MAX_FACTOR = 0.9, 0.2, 10.0
# Runs a thread integrates in lockstep (their evaluations overlap in the processor), and runs a thread
# takes from the batch at a time.
_LANES, _CHUNK = 4, 16
# SciPy's smallest relative tolerance (100 machine epsilons).
_MIN_RTOL = 100 * np.finfo(float).eps

# A line of adaptive.c that stands for one of its parts, pendulum/simulation/adaptive_<part>.c.
_PART = re.compile(r'^#include "(adaptive_\w+\.c)"$', re.MULTILINE)
_STATUS_NAMES = np.array(RUN_STATUSES)
_COMPILERS: dict = {}  # (finder, PATH) -> what the finder found, for _compiler_for

_OPENMP_PROBE = """
#include <omp.h>
int pendulum_openmp_probe(void) {
    int threads = 0;
#pragma omp parallel reduction(+ : threads)
    threads += 1;
    return threads + omp_get_max_threads();
}
"""


@dataclass(eq=False, slots=True)  # holds arrays: compare fields explicitly; not frozen: 4 us a run
class AdaptiveRuns:
    """The outcome of :func:`integrate_adaptive`: outputs, per-run status and statistics.

    Attributes
    ----------
    states : numpy.ndarray, shape (B, n_out, 4)
        The state at every output time; NaN after ``t_reached`` for a run that stopped early.
    status : numpy.ndarray of str, shape (B,)
        One of :data:`RUN_STATUSES` per run: ``"ok"`` (reached the end),
        ``"non-finite"``, ``"runaway"``, ``"max_steps"``, ``"step_too_small"``,
        ``"off-track"`` (``|x|`` exceeded ``x_max``).
    t_reached : numpy.ndarray, shape (B,)
        Time of the last accepted step, s (the end time for ``"ok"``; for
        ``"off-track"`` the time the cart reached the track's edge).
    final : numpy.ndarray, shape (B, 4)
        The state at ``t_reached`` (for ``"off-track"`` on the edge,
        ``|x| = x_max`` to the rounding of the root).
    accepted, rejected, evaluations : numpy.ndarray of int, shape (B,)
        Accepted and rejected steps, and evaluations of the right-hand side
        (the initial-step choice and the dense outputs included).
    jacobians : numpy.ndarray of int, shape (B,)
        Evaluations of the Jacobian (``"bdf"``, and ``"auto"``'s BDF stretches; 0 otherwise).
    trace : numpy.ndarray, shape (rows, 6), or None
        The accepted steps of a single run, if asked for (``trace_capacity``
        of :func:`_run_one`): with S = ``trace_samples``, S rows per accepted
        step, in order, row ``n`` being sample ``n % S + 1`` of accepted step
        ``n // S + 1``.  Sample ``k`` of the step from ``(t, y)`` of size
        ``h`` is ``(t + theta h, y(t + theta h), order)`` at ``theta = k / S``
        (``t + theta h`` in floating point), evaluated by the method's own
        dense output, the one that gives the output times (for BDF, SciPy's
        ``BdfDenseOutput``: where the order changes after a step, its
        polynomial is of the new order); the last sample (``k = S``) is
        exactly the step's end ``(t_new, y_new)``, the state the method
        carries on.  ``order`` is the BDF order of the step (1 to 5) and 0 for
        a step of DOPRI5 or DOP853.  The step that reaches the track's edge
        (``"off-track"``) ends at the event: its samples are at
        ``theta = theta_event k / S``, the last one the event state
        (``t_reached``, ``final``).  The initial state is not a row.  At most
        ``trace_capacity`` rows: the first ones, if the run had more.  The
        samples leave the steps as they are; with S > 1, DOPRI5 and DOP853
        form their dense output on every step (DOP853's three extra stages
        count in ``evaluations``).
    trace_complete : bool or None
        Whether ``trace`` holds every row of the run: it had ``accepted[0] * S``
        rows, which a capacity of that many holds.  None without a trace.

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> from pendulum.model import closed_loop_of
    >>> from pendulum.simulation import find_compiler
    >>> runs = integrate_adaptive(closed_loop_of(Unified()), [0.0, 0.3, 0.0, 0.0], Unified().vector(),
    ...                           Params().vector(), [1.0, 2.0], compiler=find_compiler())
    >>> runs.states.shape, runs.status.tolist(), bool(runs.accepted[0] > 10)
    ((1, 2, 4), ['ok'], True)
    """

    states: np.ndarray
    status: np.ndarray
    t_reached: np.ndarray
    final: np.ndarray
    accepted: np.ndarray
    rejected: np.ndarray
    evaluations: np.ndarray
    jacobians: np.ndarray
    trace: np.ndarray | None = None
    trace_complete: bool | None = None


def _driver() -> str:
    """``adaptive.c`` with each line ``#include "adaptive_<part>.c"`` replaced by that part, under ``#line`` directives
    (so that the compiler names the file it reports on); every part is in the text, and so in its hash."""
    package = resources.files("pendulum.simulation")
    main = package.joinpath("adaptive.c").read_text()
    pieces, end = ['#line 1 "adaptive.c"\n'], 0
    for match in _PART.finditer(main):
        name = match.group(1)
        part = package.joinpath(name).read_text()
        after = main.count("\n", 0, match.end()) + 2  # the number of the line after the #include
        pieces += [main[end : match.start()], f'#line 1 "{name}"\n', part.rstrip("\n"), f'\n#line {after} "adaptive.c"']
        end = match.end()
    pieces.append(main[end:])
    return "".join(pieces)


def _codes(prefix: str, names: tuple[str, ...]) -> str:
    """A C enum of ``prefix_NAME = position`` for ``names`` (``"non-finite"`` -> ``STATUS_NON_FINITE``)."""
    symbols = (prefix + "_" + re.sub(r"\W", "_", name).upper() for name in names)
    members = "".join(f"    {symbol} = {code},\n" for code, symbol in enumerate(symbols))
    return f"enum {{\n{members}}};\n"


@lru_cache(maxsize=128)  # bounded: one entry per law
def _source(loop: ClosedLoop) -> str:
    state, gains = ca.SX.sym("state", loop.n_states), ca.SX.sym("gains", loop.n_gains)
    params = ca.SX.sym("params", loop.n_params)
    rhs = ca.Function("pendulum_rhs", [state, gains, params], [loop.rhs(state, gains, params)])
    force = ca.Function("pendulum_force", [state, gains, params], [loop.force(state, gains, params)])
    # the Jacobian of the closed loop, dense and column-major, for the BDF stretches of method "auto"
    jacobian = ca.Function("pendulum_jac", [state, gains, params], [ca.densify(loop.jacobian(state, gains, params))])
    generator = ca.CodeGenerator("pendulum_rhs.c", {"with_header": False, "casadi_real": "double"})
    functions = (rhs, force, jacobian)
    for function in functions:
        generator.add(function)
    sizes = {
        "PENDULUM_NX": rhs.nnz_in(0),
        "PENDULUM_SZ_ARG": max(f.sz_arg() for f in functions),
        "PENDULUM_SZ_RES": max(f.sz_res() for f in functions),
        "PENDULUM_SZ_IW": max(f.sz_iw() for f in functions),
        "PENDULUM_SZ_W": max(f.sz_w() for f in functions),
        "PENDULUM_IX": loop.plant.roles.track,  # the track coordinate (x_max, x_ref and the runaway bound)
        "PENDULUM_IXDOT": loop.plant.roles.track_rate,
    }
    header = "".join(f"#define {name} {value}\n" for name, value in sizes.items())
    codes = _codes("METHOD", ADAPTIVE_METHODS) + _codes("STATUS", RUN_STATUSES)
    arguments = _codes("ARG", _CALL_REALS) + _codes("ARG", _CALL_INTS) + f"#define ARG_N_REALS {len(_CALL_REALS)}\n"
    return (
        f"{generator.dump()}\n/* sizes of pendulum_rhs, pendulum_force and pendulum_jac */\n{header}\n"
        "/* the codes of the methods and statuses: their positions in pendulum.simulation._adaptive's\n"
        f" * ADAPTIVE_METHODS and RUN_STATUSES */\n{codes}\n"
        "/* the arguments of pendulum_adaptive_call: their positions in _CALL_REALS and _CALL_INTS */\n"
        f"{arguments}\n{_driver()}"
    )


def adaptive_source(loop: ClosedLoop) -> str:
    """The C translation unit of the adaptive integrators of a closed loop.

    CasADi's C of ``pendulum_rhs:(state, gains, params) -> state_dot``,
    ``pendulum_force:(state, gains, params) -> u`` and
    ``pendulum_jac:(state, gains, params) -> J`` (the closed loop's ``rhs``,
    ``force`` and ``jacobian``), their sizes as macros, the method and status
    codes as C enums generated from :data:`ADAPTIVE_METHODS` and
    :data:`RUN_STATUSES`, then the driver ``adaptive.c`` with its parts
    ``adaptive_*.c`` in place.  Its SHA-256 names the cached library.

    Parameters
    ----------
    loop : ClosedLoop
        The composed closed loop (:func:`pendulum.model.closed_loop_of`).

    Returns
    -------
    str
        The C source.

    Examples
    --------
    >>> from pendulum import Unified
    >>> from pendulum.model import closed_loop_of
    >>> source = adaptive_source(closed_loop_of(Unified()))
    >>> "pendulum_rhs" in source and "pendulum_adaptive_run" in source
    True
    >>> [line.strip() for line in source.splitlines() if line.strip().startswith("METHOD_")]
    ['METHOD_DOPRI5 = 0,', 'METHOD_DOP853 = 1,', 'METHOD_BDF = 2,', 'METHOD_AUTO = 3,']
    """
    if not isinstance(loop, ClosedLoop):
        raise InputTypeError(f"loop must be a ClosedLoop (pendulum.model.closed_loop_of), got {type(loop).__name__}")
    return _source(loop)


@lru_cache(maxsize=8)
def _openmp_flags(compiler: str) -> tuple[str, ...]:
    try:
        compiled_library("pendulum_openmp_probe", _OPENMP_PROBE, compiler, ("-fopenmp",))
    except CompilerError:
        return ()
    return ("-fopenmp",)


def _available_compiler() -> str | None:
    """:func:`find_compiler`, remembered per value of ``PATH`` (the search costs ~25 us, a short run ~0.5 ms)."""
    key = (find_compiler, os.environ.get("PATH"))
    if key not in _COMPILERS:
        _COMPILERS.clear()
        _COMPILERS[key] = find_compiler()
    return _COMPILERS[key]


def _compiler_for(method: str) -> str:
    """The C compiler for an adaptive method, or a one-line CompilerError that says what to do instead."""
    compiler = _available_compiler()
    if compiler is None:
        raise CompilerError(
            f"method={method!r} runs compiled C and needs a C compiler (gcc or cc) on PATH, and none was found; "
            "install one, or use method='cvodes' (simulate) or method='compiled'/'numpy' (simulate_batch)"
        )
    return compiler


def openmp_available(compiler: str) -> bool:
    """Whether ``compiler`` builds and links OpenMP code (then batches run on several threads).

    Found by compiling a small OpenMP probe once (cached like any library).

    Parameters
    ----------
    compiler : str
        Path of the C compiler (see :func:`pendulum.simulation.find_compiler`).

    Returns
    -------
    bool
        True if the probe compiled with ``-fopenmp``, linked and ran; False
        for a compiler without OpenMP, or a program that compiles nothing
        (then a batch runs on one thread, whatever ``threads`` asks for, with
        the same results).

    Examples
    --------
    Whether or not the batch below runs on two threads, it gives what one
    thread gives, bit for bit:

    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> from pendulum.model import closed_loop_of
    >>> from pendulum.simulation import find_compiler
    >>> compiler = find_compiler()
    >>> threads = 2 if openmp_available(compiler) else 1
    >>> x0 = [[0.01, theta, 0.0, 0.0] for theta in np.linspace(-3.0, 3.0, 8)]
    >>> one, many = (integrate_adaptive(closed_loop_of(Unified()), x0, Unified().vector(), Params().vector(),
    ...                                 [2.0], compiler=compiler, threads=n) for n in (1, threads))
    >>> np.array_equal(one.states, many.states)
    True
    >>> openmp_available("no-such-compiler")  # nothing to build with
    False
    """
    return bool(_openmp_flags(compiler))


class _Library:
    """The loaded driver of one closed loop, with the ctypes signatures of its entry points."""

    def __init__(self, path: str, openmp: bool, n_states: int, n_params: int) -> None:
        self.path, self.openmp = path, openmp
        self.n_states, self.n_params = n_states, n_params
        self.results = struct.Struct(f"={1 + n_states}d5q")  # t_reached, final; the status and the four counts
        self.layouts: dict[int, struct.Struct] = {}  # a single run's arguments and inputs, by the number of gains
        library = ctypes.CDLL(path)
        p, i64, f64, i32 = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double, ctypes.c_int
        self.call = library.pendulum_adaptive_call
        self.call.restype, self.call.argtypes = i32, [p]  # one block of arguments (see _run)
        self.step = library.pendulum_adaptive_step
        self.step.restype = i32
        self.step.argtypes = [i32, p, p, p, f64, f64, f64, p, i64, p, p, p]
        self.force = library.pendulum_adaptive_force
        self.force.restype = i32
        self.force.argtypes = [i64, p, p, p, p]
        beta = library.pendulum_adaptive_beta
        beta.restype, beta.argtypes = f64, [i32]
        self.beta = {name: beta(code) for code, name in enumerate(ADAPTIVE_METHODS)}


@lru_cache(maxsize=128)  # bounded: one entry per law and compiler
def _library(loop: ClosedLoop, compiler: str) -> _Library:
    flags = ADAPTIVE_FLAGS + _openmp_flags(compiler)
    name = "pendulum_adaptive_" + re.sub(r"\W", "_", loop.key)
    path = compiled_library(name, _source(loop), compiler, flags)
    return _Library(str(path), "-fopenmp" in flags, loop.n_states, loop.n_params)


def _rows(name: str, value, size: int, names: tuple[str, ...]) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.ndim == 1:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != size or array.shape[0] == 0:
        raise InputError(
            f"{name} must have shape ({size},) or (B, {size}) ordered [{', '.join(names)}], got {np.shape(value)}"
        )
    return np.ascontiguousarray(array)


def _tolerance(name: str, value, smallest: float) -> float:
    if type(value) is float and smallest <= value < math.inf and value > 0:  # the common case
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InputError(f"{name} must be a positive number, got {value!r}")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise InputError(f"{name} must be positive and finite, got {value!r}")
    if value < smallest:
        raise InputError(f"{name} = {value:g} is below {smallest:.3g} (100 machine epsilons), which no step can meet")
    return value


def track_limit(value) -> float:
    """``value`` as a track half-length x_max, m: a positive number, ``math.inf`` (or None) for no track.

    Parameters
    ----------
    value : float or None
        The half-length of the track, centred at x = 0, m.

    Returns
    -------
    float

    Raises
    ------
    ValueError
        If ``value`` is not a real number (a bool or a string is not), or is NaN, zero or negative.

    Examples
    --------
    >>> track_limit(0.5), track_limit(math.inf), track_limit(None)
    (0.5, inf, inf)
    """
    value = limit("integrate_adaptive", "x_max", value, unit="m", allow_inf=True)
    return math.inf if value is None else value


def integrate_adaptive(
    loop: ClosedLoop,
    x0,
    gains,
    plants,
    t_out,
    *,
    compiler: str,
    method: str = "dopri5",
    rtol: float = 1e-8,
    atol: float = 1e-8,
    max_steps: int = 100_000,
    runaway: float = math.inf,
    x_ref=0.0,
    threads: int = 1,
    x_max: float = math.inf,
) -> AdaptiveRuns:
    """Integrate runs of a closed loop from t = 0 with DOPRI5, DOP853, BDF or "auto" in compiled C.

    The library is compiled on first use (a second or two) and cached on
    disk; later calls only load it.  Each run chooses its own steps; the
    output times are reached by dense output.

    Parameters
    ----------
    loop : ClosedLoop
        The composed closed loop (:func:`pendulum.model.closed_loop_of`).
    x0 : array_like, shape (B, 4) or (4,)
        Initial states at t = 0; one row shared by all runs if 1-D.
    gains : array_like, shape (B, k) or (k,)
        Gain vectors of the law, per run or shared.
    plants : array_like, shape (B, 6) or (6,)
        Plant parameters ``[M, m, l, g, beta, J]``, per run or shared.
    t_out : array_like, shape (n_out,)
        Output times, s: increasing, all after 0; the last is the end time.
    compiler : str
        Path of the C compiler (see :func:`pendulum.simulation.find_compiler`).
    method : {"dopri5", "dop853", "bdf", "auto"}
        The embedded pair, SciPy's BDF (``"bdf"``, for stiff runs), or
        ``"auto"``: DOP853 switching to BDF where the run is stiff.
    rtol, atol : float
        Relative and absolute tolerances, as in ``scipy.integrate.solve_ivp``
        (``rtol`` at least 100 machine epsilons).
    max_steps : int
        Most steps of a run, accepted and rejected; a run that needs more
        stops with status ``"max_steps"``.
    runaway : float
        A run stops with status ``"runaway"`` as soon as ``|x - x_ref|`` or
        ``|xdot|`` exceeds this after a step (default: never).
    x_ref : float or array_like, shape (B,)
        Commanded cart position of each run, for ``runaway``.
    threads : int
        Threads of a batch (ignored where the library has no OpenMP).
    x_max : float
        Half-length of the track, centred at x = 0, m (default ``math.inf``:
        no track).  A run whose cart position first exceeds it in magnitude
        stops there with status ``"off-track"``: the crossing is located in
        the step by its dense output (sampled at 7 interior points and the
        end of the step, then the Illinois method to 2^-50 of the step; an
        excursion that leaves and re-enters within 1/8 of a step is not
        seen), ``t_reached`` is the event time and ``final`` the state on
        the edge.  A run that starts with ``|x| > x_max`` stops at t = 0.

    Returns
    -------
    AdaptiveRuns
        The states at ``t_out``, and each run's status and statistics.

    Raises
    ------
    ValueError
        On bad shapes, batch sizes that differ, times that do not increase
        from after 0, an unknown method, a tolerance that is not positive,
        or a bad ``max_steps``, ``runaway``, ``threads`` or ``x_max``.
    CompilerError
        If the library cannot be compiled or loaded.

    Examples
    --------
    Two runs of case 1, one with the cart 1 cm off and one 2 cm off, to 5 s:

    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> from pendulum.model import closed_loop_of
    >>> from pendulum.simulation import find_compiler
    >>> runs = integrate_adaptive(closed_loop_of(Unified()), [[0.01, np.pi, 0, 0], [0.02, np.pi, 0, 0]],
    ...                           Unified().vector(), Params().vector(), np.linspace(0.5, 5.0, 10),
    ...                           compiler=find_compiler(), method="dop853", rtol=1e-10, atol=1e-10)
    >>> runs.states.shape, runs.status.tolist()
    ((2, 10, 4), ['ok', 'ok'])

    On a track of half-length 0.5 m, case 1 leaves it during the swing-up:

    >>> on_track = integrate_adaptive(closed_loop_of(Unified()), [0.01, np.pi, 0, 0], Unified().vector(),
    ...                               Params().vector(), [5.0], compiler=find_compiler(), x_max=0.5)
    >>> on_track.status.tolist(), round(float(on_track.t_reached[0]), 4), round(float(on_track.final[0, 0]), 9)
    (['off-track'], 0.2574, 0.5)
    """
    if not isinstance(loop, ClosedLoop):
        raise InputTypeError(f"loop must be a ClosedLoop (pendulum.model.closed_loop_of), got {type(loop).__name__}")
    if method not in ADAPTIVE_METHODS:
        raise InputError(f"unknown adaptive method {method!r}; expected one of {', '.join(ADAPTIVE_METHODS)}")
    rtol = _tolerance("rtol", rtol, _MIN_RTOL)
    atol = _tolerance("atol", atol, 0.0)
    max_steps = check_max_steps(max_steps, "integrate_adaptive")
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise InputError(f"threads must be a positive integer, got {threads!r}")
    runaway = float(runaway)
    if not runaway > 0:
        raise InputError(f"runaway must be positive, got {runaway!r}")
    x_max = track_limit(x_max)
    times = np.ascontiguousarray(t_out, dtype=float)
    if times.ndim != 1 or times.size == 0 or not np.isfinite(times).all():
        raise InputError(f"t_out must be a non-empty 1-D array of finite times, got shape {times.shape}")
    if times[0] <= 0 or np.any(np.diff(times) <= 0):
        raise InputError("t_out must increase strictly, from a first time after 0")
    states0 = _rows("x0", x0, loop.n_states, loop.plant.state_names)
    gain_rows = _rows("gains", gains, loop.n_gains, tuple(f"gains[{j}]" for j in range(loop.n_gains)))
    plant_rows = _rows("plants", plants, loop.n_params, tuple(p.name for p in loop.plant.parameters))
    refs = np.ascontiguousarray(np.atleast_1d(np.asarray(x_ref, dtype=float)))
    if refs.ndim != 1:
        raise InputError(f"x_ref must be a number or a 1-D array, got shape {refs.shape}")
    arrays = {"x0": states0, "gains": gain_rows, "plants": plant_rows, "x_ref": refs}
    sizes = {name: a.shape[0] for name, a in arrays.items() if a.shape[0] != 1}
    if len(set(sizes.values())) > 1:
        raise InputError("batch sizes differ: " + ", ".join(f"{k} has {v} rows" for k, v in sizes.items()))
    if not all(np.isfinite(a).all() for a in arrays.values()):
        raise InputError("x0, gains, plants and x_ref must be finite")
    batch = next(iter(sizes.values()), 1)
    library = _library(loop, compiler)
    return _run(library, method, batch, states0, gain_rows, plant_rows, refs, times, rtol, atol, int(max_steps),
                runaway, library.beta[method], int(threads), _LANES, x_max=x_max)  # fmt: skip


def _force(loop: ClosedLoop, compiler: str, states: np.ndarray, gains: np.ndarray, plant: np.ndarray) -> np.ndarray:
    """The control force (N,) at the states (N, 4) of one run, by the compiled library of the loop."""
    library = _library(loop, compiler)
    states = np.ascontiguousarray(states, dtype=float)
    gains, plant = np.ascontiguousarray(gains, dtype=float), np.ascontiguousarray(plant, dtype=float)
    u = np.empty(states.shape[0])
    library.force(states.shape[0], states.ctypes.data, gains.ctypes.data, plant.ctypes.data, u.ctypes.data)
    return u


def _run_one(
    loop: ClosedLoop,
    compiler: str,
    method: str,
    state0: np.ndarray,
    gains: np.ndarray,
    plant: np.ndarray,
    t_out: np.ndarray,
    rtol: float,
    atol: float,
    max_steps: int,
    x_max: float = math.inf,
    out: np.ndarray | None = None,
    trace_capacity: int = 0,
    trace_samples: int = 1,
    runaway: float = math.inf,
    x_ref: float = 0.0,
) -> OneRun:
    """One run for :func:`pendulum.simulate`, which has validated everything but the adaptive tolerances and the
    trace (``out``: where the (n_out, 4) states go, C-contiguous).  ``trace_capacity`` > 0 records up to that many
    rows of the accepted steps, ``trace_samples`` rows per step (see :class:`AdaptiveRuns`, ``trace``); the run
    stops where ``|x - x_ref|`` or ``|xdot|`` exceeds ``runaway``."""
    rtol, atol = _tolerance("rtol", rtol, _MIN_RTOL), _tolerance("atol", atol, 0.0)
    trace_capacity = _count("trace_capacity", trace_capacity, 0)
    trace_samples = _count("trace_samples", trace_samples, 1)
    library = _library(loop, compiler)
    out = np.empty((t_out.size, loop.n_states)) if out is None else out
    return _call_one(library, method, state0, gains, plant, float(x_ref), t_out, rtol, atol, max_steps, runaway,
                     library.beta[method], out, trace_capacity, trace_samples, x_max)  # fmt: skip


def _count(name: str, value, smallest: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < smallest:
        raise InputError(f"{name} must be an integer of at least {smallest}, got {value!r}")
    return int(value)


class _Scratch(threading.local):
    """A per-thread block of 8-byte slots at a known address: the arguments of a call of the driver (see
    pendulum_adaptive_call) and, for a single run, its inputs and small results, written and read with
    :mod:`struct`.  For a run of ``simulate`` this is ~5 us of Python where ctypes' 33 argument conversions,
    the addresses of nine arrays and numpy's assignments from Python numbers took ~30."""

    def __init__(self) -> None:
        self.size = 0

    def at_least(self, size: int) -> _Scratch:
        if size > self.size:
            self.block = (ctypes.c_double * size)()
            self.address, self.size = ctypes.addressof(self.block), size
        return self


_SCRATCH = _Scratch()
# The block's arguments (native byte order, 8 bytes each, no padding), then a single run's inputs and results.
_ARGUMENTS = f"={len(_CALL_REALS)}d{len(_CALL_INTS)}q"


@dataclass(eq=False, slots=True)
class OneRun:
    """The outcome of a single run (:func:`_run_one`) in Python numbers: what :class:`AdaptiveRuns` holds for a
    batch, without the arrays (a run of ``simulate`` reads them in microseconds)."""

    states: np.ndarray  # (n_out, 4)
    status: str
    t_reached: float
    final: tuple[float, ...]
    accepted: int
    rejected: int
    evaluations: int
    jacobians: int
    trace: np.ndarray | None = None
    trace_complete: bool | None = None


def _call_one(
    library: _Library,
    method: str,
    state0: np.ndarray,
    gains: np.ndarray,
    plant: np.ndarray,
    x_ref: float,
    times: np.ndarray,
    rtol: float,
    atol: float,
    max_steps: int,
    runaway: float,
    beta: float,
    out: np.ndarray,
    trace_capacity: int = 0,
    trace_samples: int = 1,
    x_max: float = math.inf,
) -> OneRun:
    """One run through the driver (validated inputs; ``out`` a C-contiguous (n_out, 4) array for the states):
    its arguments, inputs and results in the thread's block of :class:`_Scratch`."""
    n_states, n_gains, n_params, results = library.n_states, gains.size, library.n_params, library.results
    layout = library.layouts.get(n_gains)
    if layout is None:
        layout = library.layouts[n_gains] = struct.Struct(f"{_ARGUMENTS}{n_states + n_gains + n_params + 1}d")
    scratch = _SCRATCH.at_least(layout.size // 8 + results.size // 8)
    base = scratch.address
    o_x0 = base + 8 * _CALL_SLOTS
    o_gains = o_x0 + 8 * n_states
    o_plant = o_gains + 8 * n_gains
    o_ref = o_plant + 8 * n_params
    o_reached = base + layout.size  # the results after the inputs: t_reached, final, the status, the counts
    o_status = o_reached + 8 * (1 + n_states)
    trace = np.zeros((trace_capacity, 2 + n_states)) if trace_capacity else None
    layout.pack_into(
        scratch.block, 0, *_call_reals(runaway, x_max, rtol, atol, beta),
        ADAPTIVE_METHODS.index(method), 1, o_x0, 0, o_gains, 0, o_plant, 0, o_ref, 0, _address(times), times.size,
        max_steps, 1, 1, _CHUNK, _address(out), o_status, o_status + 8, o_reached, o_reached + 8,
        0 if trace is None else trace.ctypes.data, trace_capacity, trace_samples,
        *state0.tolist(), *gains.tolist(), *plant.tolist(), x_ref,
    )  # fmt: skip
    error = library.call(base)
    if error != 0:  # pragma: no cover - the arguments were validated
        raise RuntimeError(f"pendulum_adaptive_call returned {error}")
    t_reached, *final, code, accepted, rejected, evaluations, jacobians = results.unpack_from(
        scratch.block, layout.size
    )
    complete = None
    if trace is not None:
        rows = accepted * trace_samples
        trace, complete = trace[: min(rows, trace_capacity)], rows <= trace_capacity
    return OneRun(out, RUN_STATUSES[code], t_reached, tuple(final), accepted, rejected, evaluations, jacobians,
                  trace, complete)  # fmt: skip


def _run(
    library: _Library,
    method: str,
    batch: int,
    states0: np.ndarray,
    gain_rows: np.ndarray,
    plant_rows: np.ndarray,
    refs: np.ndarray,
    times: np.ndarray,
    rtol: float,
    atol: float,
    max_steps: int,
    runaway: float,
    beta: float,
    threads: int,
    lanes: int,
    trace_capacity: int = 0,
    x_max: float = math.inf,
    out: np.ndarray | None = None,
    trace_samples: int = 1,
) -> AdaptiveRuns:
    """The call into the driver (validated inputs; ``beta`` and ``lanes`` are for tests; ``out``, a C-contiguous
    (batch, n_out, 4) array to write the states into; the trace, ``trace_capacity`` rows of ``trace_samples``
    per accepted step, is for a batch of one run: see :class:`AdaptiveRuns`)."""
    out = np.empty((batch, times.size, library.n_states)) if out is None else out
    if batch == 1:
        one = _call_one(
            library, method, states0.reshape(-1), gain_rows.reshape(-1), plant_rows.reshape(-1), float(refs[0]),
            times, rtol, atol, max_steps, runaway, beta, out[0], trace_capacity, trace_samples, x_max,
        )  # fmt: skip
        return AdaptiveRuns(
            states=out, status=np.array([one.status]), t_reached=np.array([one.t_reached]),
            final=np.array([one.final]), accepted=np.array([one.accepted]), rejected=np.array([one.rejected]),
            evaluations=np.array([one.evaluations]), jacobians=np.array([one.jacobians]), trace=one.trace,
            trace_complete=one.trace_complete,
        )  # fmt: skip
    scratch = _SCRATCH.at_least(_CALL_SLOTS)
    status = np.empty(batch, dtype=np.int64)
    stats = np.empty((batch, 4), dtype=np.int64)
    t_reached = np.empty(batch)
    final = np.empty((batch, library.n_states))
    inputs = [v for rows in (states0, gain_rows, plant_rows, refs) for v in (rows.ctypes.data, _stride(rows))]
    struct.pack_into(
        _ARGUMENTS, scratch.block, 0, *_call_reals(runaway, x_max, rtol, atol, beta),
        ADAPTIVE_METHODS.index(method), batch, *inputs, _address(times), times.size, max_steps, threads, lanes,
        _CHUNK, _address(out), *(a.ctypes.data for a in (status, stats, t_reached, final)), 0, 0, 1,
    )  # fmt: skip
    error = library.call(scratch.address)
    if error != 0:  # pragma: no cover - the arguments were validated above
        raise RuntimeError(f"pendulum_adaptive_call returned {error}")
    return AdaptiveRuns(
        states=out, status=_STATUS_NAMES[status], t_reached=t_reached, final=final, accepted=stats[:, 0],
        rejected=stats[:, 1], evaluations=stats[:, 2], jacobians=stats[:, 3],
    )  # fmt: skip


def _call_reals(runaway: float, x_max: float, rtol: float, atol: float, beta: float) -> tuple[float, ...]:
    """The reals of a call, in the order of _CALL_REALS (t0 = 0; SciPy's step-size controller)."""
    return (runaway, x_max, 0.0, rtol, atol, _SAFETY, _MIN_FACTOR, _MAX_FACTOR, beta)


def _address(array: np.ndarray) -> int:
    """The address of an array's data (``array.ctypes.data``; for a writable array by a way three times faster)."""
    if array.flags.writeable and array.flags.c_contiguous:
        return ctypes.addressof(ctypes.c_byte.from_buffer(array))
    return array.ctypes.data


def _stride(rows: np.ndarray) -> int:
    """The stride of a run's row in ``rows`` (0: one row shared by all runs)."""
    return 0 if rows.shape[0] == 1 else rows.shape[1] if rows.ndim == 2 else 1
