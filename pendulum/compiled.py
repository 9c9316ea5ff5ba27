"""Fixed-step RK4 integrators of the closed loop, as CasADi graphs and as compiled C.

One integrator is built per configuration ``(steps_per_output, n_outputs)``:
``rk4(x0, gains, params, h) -> X`` takes ``n_outputs`` output intervals of
``steps_per_output`` classical Runge-Kutta steps of size ``h`` each on the
generated closed loop ``f_cl`` (law (9) on eqs. (1)-(2)), and returns the
states at the end of every output interval as a (4, n_outputs) matrix.

:func:`rk4_graph` is the CasADi Function itself (evaluated by CasADi's
virtual machine; used by ``simulate(method="rk4")``).  :func:`rk4_compiled`
is the same Function turned into C by CasADi's code generator, compiled with
the system C compiler into a shared library, cached on disk by a hash of the
C source, the compiler and its flags, and loaded with ``casadi.external``.
:func:`rk4_numpy` is the numpy-vectorised RK4 used where no compiler exists.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from pendulum.errors import PendulumError
from pendulum.functions import casadi_function, numpy_expressions

__all__ = [
    "CFLAGS",
    "CompilerError",
    "cache_dir",
    "find_compiler",
    "library_path",
    "rk4_compiled",
    "rk4_graph",
    "rk4_numpy",
]

#: Flags the generated C is compiled with.  No ``-march=native`` (a cached
#: library must run on any machine sharing the cache directory) and no
#: ``-ffast-math`` (non-finite values must propagate so that divergent runs
#: are detected).
CFLAGS: tuple[str, ...] = ("-O3", "-fPIC", "-shared")

# Augmented state of the generated loop: z = [x (4), gains (6), params (6), h (1)].
_NZ = 17


class CompilerError(PendulumError):
    """The C compiler failed on the generated code (the message holds its output)."""


def find_compiler() -> str | None:
    """The C compiler used for the batch integrator: ``gcc``, else ``cc``, else None.

    Examples
    --------
    >>> find_compiler() is None or Path(find_compiler()).name in ("gcc", "cc")
    True
    """
    return shutil.which("gcc") or shutil.which("cc")


def cache_dir() -> Path:
    """Where compiled integrators are kept.

    ``$PENDULUM_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/pendulum``, else
    ``~/.cache/pendulum``.  Libraries are named by a hash of their source and
    compiler flags, so the directory can be shared and deleted at any time.

    Examples
    --------
    >>> cache_dir().name == "pendulum" or "PENDULUM_CACHE_DIR" in os.environ
    True
    """
    if os.environ.get("PENDULUM_CACHE_DIR"):
        return Path(os.environ["PENDULUM_CACHE_DIR"]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base).expanduser() / "pendulum"


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _step(plant: tuple[float, ...] | None = None) -> ca.Function:
    """One classical RK4 step on the augmented state z = [x, gains, params, h].

    With ``plant`` given, the plant parameters are numeric constants instead
    (z = [x, gains, h]): CasADi then folds every parameter-only subexpression
    of ``f_cl`` at generation time, which makes the compiled step about 25 %
    faster.  Used when all runs of a batch share one plant.
    """
    f_cl = casadi_function("f_cl")
    z = ca.SX.sym("z", _NZ if plant is None else _NZ - 6)
    x, gains, h = z[:4], z[4:10], z[-1]
    params = z[10:16] if plant is None else ca.DM(plant)
    k1 = f_cl(x, gains, params)
    k2 = f_cl(x + h / 2 * k1, gains, params)
    k3 = f_cl(x + h / 2 * k2, gains, params)
    k4 = f_cl(x + h * k3, gains, params)
    # gains, params and h ride along unchanged, so the loops need no broadcast copies.
    return ca.Function("rk4_step", [z], [ca.vertcat(x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), z[4:])])


def _name(steps_per_output: int, n_outputs: int, plant: tuple[float, ...] | None = None) -> str:
    return f"pendulum_rk4_{steps_per_output}x{n_outputs}" + ("" if plant is None else "_plant")


def _plant(plant) -> tuple[float, ...] | None:
    if plant is None:
        return None
    values = tuple(float(v) for v in np.asarray(plant, dtype=float).ravel())
    if len(values) != 6:
        raise ValueError(f"plant must hold the 6 parameters [M, m, l, g, beta, J], got {len(values)}")
    return values


def rk4_graph(steps_per_output: int, n_outputs: int, plant=None) -> ca.Function:
    """The RK4 integrator ``rk4(x0, gains, params, h) -> X (4, n_outputs)`` as a CasADi Function.

    Built once per configuration and cached.  The loops are CasADi ``fold``
    (steps within an output interval) and ``mapaccum`` (output intervals).

    Parameters
    ----------
    steps_per_output : int
        RK4 steps of size ``h`` between two outputs (>= 1).
    n_outputs : int
        Number of output intervals (>= 1); the states after each are returned.
    plant : array_like of 6 floats, optional
        If given, these plant parameters ``[M, m, l, g, beta, J]`` are built
        into the Function as constants and its ``params`` input is ignored.

    Returns
    -------
    casadi.Function
        Inputs ``x0`` (4), ``gains`` (6), ``params`` (6), ``h`` (1); output
        ``X`` (4 x n_outputs), column j the state at time ``(j + 1) h steps_per_output``.

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> F = rk4_graph(10, 2)
    >>> X = np.array(F([0.0, 0.0, 0.0, 0.0], Unified().vector(), Params().vector(), 1e-3))
    >>> X.shape, float(abs(X).max())
    ((4, 2), 0.0)
    """
    if steps_per_output < 1 or n_outputs < 1:
        raise ValueError(f"steps_per_output and n_outputs must be >= 1, got {steps_per_output}, {n_outputs}")
    return _graph(int(steps_per_output), int(n_outputs), _plant(plant))


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _graph(steps_per_output: int, n_outputs: int, plant: tuple[float, ...] | None) -> ca.Function:
    interval = _step(plant).fold(steps_per_output)
    outputs = interval.mapaccum("outputs", n_outputs)
    x0, gains, params, h = ca.MX.sym("x0", 4), ca.MX.sym("gains", 6), ca.MX.sym("params", 6), ca.MX.sym("h")
    Z = outputs(ca.vertcat(x0, gains, h) if plant is not None else ca.vertcat(x0, gains, params, h))
    return ca.Function(_name(steps_per_output, n_outputs, plant), [x0, gains, params, h], [Z[:4, :]],
                       ["x0", "gains", "params", "h"], ["X"])


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _source(steps_per_output: int, n_outputs: int, plant: tuple[float, ...] | None) -> str:
    generator = ca.CodeGenerator(f"{_name(steps_per_output, n_outputs, plant)}.c", {"with_header": False})
    generator.add(rk4_graph(steps_per_output, n_outputs, plant))
    return generator.dump()


def library_path(steps_per_output: int, n_outputs: int, compiler: str, plant=None) -> tuple[Path, str]:
    """Path of the cached shared library for a configuration, and its C source.

    The file name carries the first 16 hex digits of the SHA-256 of the C
    source, the compiler path, :data:`CFLAGS` and the CasADi version.

    Parameters
    ----------
    steps_per_output, n_outputs, plant
        As for :func:`rk4_graph`.
    compiler : str
        Path of the C compiler.

    Returns
    -------
    tuple of (pathlib.Path, str)
        Where the library is (or will be) cached, and the generated C source.

    Examples
    --------
    >>> path, source = library_path(10, 2, "gcc")
    >>> path.suffix, "pendulum_rk4_10x2" in source
    ('.so', True)
    """
    plant = _plant(plant)
    source = _source(steps_per_output, n_outputs, plant)
    digest = hashlib.sha256("\0".join([source, compiler, *CFLAGS, ca.__version__]).encode()).hexdigest()
    return cache_dir() / f"{_name(steps_per_output, n_outputs, plant)}_{digest[:16]}.so", source


def _compile(source: str, target: Path, compiler: str) -> None:
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        build_dir = tempfile.TemporaryDirectory(dir=target.parent, prefix=".build-")
    except OSError as error:
        raise CompilerError(f"cannot write compiled integrators to {target.parent} ({error.strerror or error}); "
                            "set PENDULUM_CACHE_DIR to a writable directory") from None
    with build_dir as build:
        c_file = Path(build) / "rk4.c"
        c_file.write_text(source)
        partial = Path(build) / target.name
        result = subprocess.run(
            [compiler, *CFLAGS, str(c_file), "-o", str(partial), "-lm"], capture_output=True, text=True
        )
        if result.returncode != 0:
            raise CompilerError(f"{compiler} failed on the generated RK4 code: {result.stderr.strip()[:2000]}")
        os.replace(partial, target)  # atomic: concurrent processes never see half a library


@lru_cache(maxsize=128)  # bounded: sweeps over plants or horizons must not grow memory without end
def _load(path: str, name: str) -> ca.Function:
    return ca.external(name, path)


def rk4_compiled(steps_per_output: int, n_outputs: int, compiler: str, plant=None) -> ca.Function:
    """The integrator of :func:`rk4_graph` as compiled C, loaded with ``casadi.external``.

    The C source is generated, hashed and looked up in :func:`cache_dir`;
    only on a miss is it compiled (about a second).  The loaded Function is
    kept for the life of the process.

    Parameters
    ----------
    steps_per_output, n_outputs, plant
        As for :func:`rk4_graph`.
    compiler : str
        Path of the C compiler (see :func:`find_compiler`).

    Returns
    -------
    casadi.Function
        Same inputs and outputs as :func:`rk4_graph`; map it over a batch.

    Raises
    ------
    CompilerError
        If the compiler fails.

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> F = rk4_compiled(10, 2, find_compiler())
    >>> X = np.array(F([0.01, np.pi, 0.0, 0.0], Unified().vector(), Params().vector(), 1e-3))
    >>> bool(np.allclose(X, np.array(rk4_graph(10, 2)([0.01, np.pi, 0, 0], Unified().vector(),
    ...                                                Params().vector(), 1e-3)), rtol=0, atol=1e-14))
    True
    """
    plant = _plant(plant)
    path, source = library_path(steps_per_output, n_outputs, compiler, plant)
    if not path.exists():
        _compile(source, path, compiler)
    return _load(str(path), _name(steps_per_output, n_outputs, plant))


def rk4_numpy(x0: np.ndarray, gains: np.ndarray, params: np.ndarray, h: float, steps_per_output: int,
              n_outputs: int) -> np.ndarray:
    """The same RK4 integration, vectorised with numpy over the batch (no compiler needed).

    Parameters
    ----------
    x0 : numpy.ndarray, shape (4, B)
        Initial states, one column per run.
    gains, params : numpy.ndarray, shape (6, B) or (6, 1)
        Per-run or shared gains ``[k1, k2, k3, k4, c, x_ref]`` and plant ``[M, m, l, g, beta, J]``.
    h : float
        Step, s.
    steps_per_output, n_outputs : int
        As for :func:`rk4_graph`.

    Returns
    -------
    numpy.ndarray, shape (4, n_outputs, B)
        States after each output interval.

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> X = rk4_numpy(np.zeros((4, 3)), Unified().vector()[:, None], Params().vector()[:, None], 1e-3, 5, 2)
    >>> X.shape
    (4, 2, 3)
    """
    f_cl = numpy_expressions("f_cl")
    batch = x0.shape[1]
    g, p = list(gains), list(params)

    def rhs(state: np.ndarray) -> np.ndarray:
        (rows,) = f_cl(state, g, p, np)
        return np.stack(np.broadcast_arrays(*rows, np.empty(batch))[:4])

    out = np.empty((4, n_outputs, batch))
    state = np.array(x0, dtype=float)
    with np.errstate(all="ignore"):  # divergent runs overflow to inf/NaN; they are flagged by the caller
        for j in range(n_outputs):
            for _ in range(steps_per_output):
                k1 = rhs(state)
                k2 = rhs(state + h / 2 * k1)
                k3 = rhs(state + h / 2 * k2)
                k4 = rhs(state + h * k3)
                state = state + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            out[:, j, :] = state
    return out
