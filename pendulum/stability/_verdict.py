"""Admissibility verdicts fused into one compiled pass: coefficients, determinants and their rounding bound.

For a batch of gains, one CasADi Function evaluates, per row and without
intermediate arrays: the characteristic coefficients of both equilibria (from
their emitted affine forms in the gains, evaluated once for the plant), the
upright Hurwitz determinants (:func:`quartic_determinants`), their
rounding-error bound (:func:`quartic_magnitudes` times :data:`ROUNDING_BOUND`),
and decides each row into one code: admissible or not (certain: every
determinant clears its bound and the coefficients are in range), unsure, or
overflowed.  It is code-generated once per
controller, compiled into the verified cache and mapped over the rows on all
cores.  Rows that are not certain go to the exact rational count of
:func:`hurwitz`, so the verdict stays exact; without a compiler the same
arithmetic runs in numpy.
"""

from __future__ import annotations

import ctypes
import hashlib
from functools import lru_cache

import casadi as ca
import numpy as np

from pendulum.model import SIGNATURES, evaluate
from pendulum.simulation import CompilerError, compiled_library, find_compiler
from pendulum.stability._hurwitz import BOUND_RANGE, ROUNDING_BOUND, quartic_determinants, quartic_magnitudes

__all__ = ["NO", "NONFINITE", "UNSURE", "YES", "verdict_codes"]


@lru_cache(maxsize=16)
def _kernel(emitted: str, n_gains: int) -> ca.Function:
    """The fused verdict ``(gains[k], C_up, C_down) -> flags[4]`` as an SX Function.

    ``C_up``, ``C_down`` ((n + 1) x (k + 1)) are the emitted affine forms of the characteristic
    coefficients for one plant (``charpoly_<emitted>_<eq>_affine``): per row only the products
    with the gains are left, no plant arithmetic and no division.
    """
    gains = ca.SX.sym("gains", n_gains)
    rows = SIGNATURES[f"charpoly_{emitted}_up_affine"]["outputs"][0][1]
    c_up, c_down = ca.SX.sym("C_up", rows, n_gains + 1), ca.SX.sym("C_down", rows, n_gains + 1)
    up = c_up[:, 0] + ca.mtimes(c_up[:, 1:], gains)
    down = c_down[:, 0] + ca.mtimes(c_down[:, 1:], gains)
    a = [up[i] for i in range(1, 5)]
    deltas = quartic_determinants(*a)
    bounds = [ROUNDING_BOUND * m for m in quartic_magnitudes(*(ca.fabs(v) for v in a))]
    low, high = BOUND_RANGE
    # Flags are 0/1 numbers combined by products (and) and fmax (or): C's && and || would branch on
    # random data, and the mispredictions cost more than the arithmetic.
    certain = 1
    for delta, bound in zip(deltas, bounds, strict=True):
        certain = certain * (ca.fabs(delta) > bound)
    for v in a:
        certain = certain * (ca.fabs(v) <= high) * ca.fmax(v == 0, ca.fabs(v) >= low)
    stable = certain
    for delta in deltas:
        stable = stable * (delta > 0)
    negative, finite = 0, 1
    for i in range(1, 5):
        finite = finite * (ca.fabs(up[i]) < np.inf) * (ca.fabs(down[i]) < np.inf)
        negative = ca.fmax(negative, down[i] < 0)
    flags = ca.vertcat(stable, certain, negative, finite)
    digest = hashlib.sha256(f"{emitted}:{n_gains}".encode()).hexdigest()[:8]
    return ca.Function(
        f"pendulum_verdict_{emitted}_{digest}", [gains, c_up, c_down], [flags], ["gains", "C_up", "C_down"], ["flags"]
    )


# A loop over the rows around the generated kernel: one C call for the whole batch, the rows shared
# between the cores by OpenMP (where the compiler has it).  Each row gives one byte: its verdict code.
_DRIVER = """
#include <stddef.h>
void verdict_rows(const casadi_real* gains, long n_given, const casadi_real* base, const casadi_real* c_up,
                  const casadi_real* c_down, unsigned char* codes, long n) {
  long i;
  #pragma omp parallel for schedule(static)
  for (i = 0; i < n; ++i) {
    const casadi_real* arg[%(sz_arg)d];
    casadi_real* res[%(sz_res)d];
    casadi_int iw[%(sz_iw)d];
    casadi_real w[%(sz_w)d];
    casadi_real row[%(n_gains)d], flags[4];
    long j;
    for (j = 0; j < %(n_gains)d; ++j) row[j] = j < n_given ? gains[i * n_given + j] : base[j];
    arg[0] = row;
    arg[1] = c_up;
    arg[2] = c_down;
    res[0] = flags;
    %(name)s(arg, res, iw, w, 0);
    /* flags: up stable (certain), certain, down has a negative coefficient, finite */
    codes[i] = (unsigned char) (flags[3] == 0 ? %(NONFINITE)d : flags[1] == 0 ? %(UNSURE)d
                                : %(YES)d * (flags[0] * flags[2] != 0));
  }
}
"""

#: Verdict codes of :func:`verdict_codes`, one byte per row.
NO, YES, UNSURE, NONFINITE = 0, 1, 2, 3


@lru_cache(maxsize=16)
def _library(emitted: str, n_gains: int, compiler: str) -> ctypes.CDLL:
    kernel = _kernel(emitted, n_gains)
    generator = ca.CodeGenerator(f"{kernel.name()}.c", {"with_header": False})
    generator.add(kernel)
    sizes = {
        "sz_arg": kernel.sz_arg(),
        "sz_res": kernel.sz_res(),
        "sz_iw": max(1, kernel.sz_iw()),
        "sz_w": max(1, kernel.sz_w()),
        "name": kernel.name(),
        "n_gains": n_gains,
        "NO": NO,
        "YES": YES,
        "UNSURE": UNSURE,
        "NONFINITE": NONFINITE,
    }
    source = generator.dump() + _DRIVER % sizes
    # -fno-semantic-interposition lets gcc inline the generated kernel into the loop of a shared
    # library (it is a global symbol): 4x faster per row here.
    flags = ("-fno-semantic-interposition",)
    try:
        path = compiled_library(kernel.name(), source, compiler, flags=(*flags, "-fopenmp"))
    except CompilerError:  # a compiler without OpenMP: the same loop on one core
        path = compiled_library(kernel.name(), source, compiler, flags=flags)
    library = ctypes.CDLL(str(path))
    real = ctypes.POINTER(ctypes.c_double)
    library.verdict_rows.argtypes = [
        real,
        ctypes.c_long,
        real,
        real,
        real,
        ctypes.POINTER(ctypes.c_ubyte),
        ctypes.c_long,
    ]
    library.verdict_rows.restype = None
    return library


def verdict_codes(emitted: str, gains: np.ndarray, base: np.ndarray, params: np.ndarray) -> np.ndarray | None:
    """One verdict code per gain row (:data:`NO`, :data:`YES`, :data:`UNSURE`, :data:`NONFINITE`); None without C.

    Parameters
    ----------
    emitted : str
        The controller's emitted analysis (``"unified"``).
    gains : numpy.ndarray, shape (B, j)
        The first j gains of each row.
    base : numpy.ndarray, shape (k,)
        The controller's gains, which fill columns j.. of every row.
    params : numpy.ndarray, shape (6,)
        The plant.

    Returns
    -------
    numpy.ndarray of uint8, shape (B,), or None
        ``YES``/``NO``: admissible or not, certain in float; ``UNSURE``: a
        determinant within its rounding bound (decide exactly);
        ``NONFINITE``: a coefficient overflowed.  None where no C compiler is
        found or it fails (the caller then uses numpy).

    Examples
    --------
    >>> import numpy as np
    >>> from pendulum import Params, Unified
    >>> codes = verdict_codes("unified", np.array([[2.0, 140.0], [2.0, 30.0], [0.0, 140.0]]), Unified().vector(),
    ...                       Params().vector())
    >>> None if codes is None else codes.tolist()  # the paper's gains; k2 = 30; k1 = 0 (a root at 0)
    [1, 0, 2]
    """
    compiler = find_compiler()
    if compiler is None:
        return None
    try:
        library = _library(emitted, base.size, compiler)
    except CompilerError:
        return None
    gains = np.ascontiguousarray(gains, dtype=float)
    base = np.ascontiguousarray(base, dtype=float)
    # CasADi matrices are column-major: pass each (n + 1, k + 1) form in Fortran order
    forms = [np.asfortranarray(evaluate(f"charpoly_{emitted}_{which}_affine", params)[0]) for which in ("up", "down")]
    codes = np.empty(gains.shape[0], dtype=np.uint8)
    real = ctypes.POINTER(ctypes.c_double)
    library.verdict_rows(
        gains.ctypes.data_as(real),
        gains.shape[1],
        base.ctypes.data_as(real),
        forms[0].ctypes.data_as(real),
        forms[1].ctypes.data_as(real),
        codes.ctypes.data_as(ctypes.POINTER(ctypes.c_ubyte)),
        gains.shape[0],
    )
    return codes
