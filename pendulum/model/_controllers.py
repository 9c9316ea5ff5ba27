"""The controller seam: one protocol for every control law, law (9) as :class:`Unified`, and user laws.

A controller is anything with these members (checked by :func:`check_controller`):

``name`` : str
    A short identifier (``"unified"``).
``gain_names`` : tuple of str
    The names of its gain vector, in order.
``vector()`` -> numpy.ndarray
    Its gains as a vector ordered like ``gain_names``.
``law()`` -> casadi.Function
    The control law ``(state[4], gains[k], params[6]) -> u``, the force on the
    cart in N.  Every simulator composes the closed loop ``f(x, u(x))`` from it.
``with_gains(gains)`` -> controller
    The same law with another gain vector (used to rebuild per-run controllers).
``x_ref`` : float
    The commanded cart position, m, that metrics and run statuses measure
    against.  Where one of the gains is named ``"x_ref"`` (or after the plant's
    track coordinate, ``"<track>_ref"``: ``"phi_ref"`` on the Furuta pendulum),
    per-run gain rows carry it in that column (:func:`reference_gain`).
``emitted`` : str or None
    The name under which derive/ emitted this law's closed-loop linearisation
    (``A_<emitted>_up``, ``charpoly_<emitted>_up``, ...); None for a law with
    none, to which the closed-form stability analysis does not apply.
``plant`` : Plant, optional
    The plant the law is written for (:func:`pendulum.plant`); a controller
    without the member is the cart-pole's.  Its ``law()`` then takes that
    plant's state and parameters, and ``x_ref`` is the commanded value of the
    plant's track coordinate (:attr:`pendulum.model.Plant.track`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields, replace
from functools import lru_cache
from operator import attrgetter
from typing import ClassVar, Protocol, runtime_checkable

import casadi as ca
import numpy as np

from pendulum._validate import finite_array, real_number
from pendulum.errors import InputError, InputTypeError
from pendulum.model._functions import EMITTED_CONTROLLERS, STATE_NAMES, casadi_function
from pendulum.model._params import Params
from pendulum.model._plant import Plant
from pendulum.model._plants import plant as _plant_named
from pendulum.model._plants import plant_of

__all__ = [
    "GAIN_NAMES",
    "LINEAR_GAIN_NAMES",
    "CasadiController",
    "Controller",
    "LinearFeedback",
    "SampledController",
    "Unified",
    "check_controller",
    "check_plants_match",
    "controller_plant",
    "gain_rows",
    "is_sampled_only",
    "reference_gain",
    "x_refs",
]

#: Order of the gains vector of law (9), as emitted by derive/.
GAIN_NAMES: tuple[str, ...] = tuple(EMITTED_CONTROLLERS["unified"]["gains"])
_GAINS_OF = attrgetter(*GAIN_NAMES)  # the gains in the generated code's order, as one tuple


@runtime_checkable
class Controller(Protocol):
    """The protocol every controller implements (see :mod:`pendulum.model` for the members).

    Examples
    --------
    >>> isinstance(Unified(), Controller), isinstance(Params(), Controller)  # a plant is not a controller
    (True, False)
    """

    name: str
    gain_names: tuple[str, ...]
    x_ref: float
    emitted: str | None

    def vector(self) -> np.ndarray: ...

    def law(self) -> ca.Function: ...

    def with_gains(self, gains) -> Controller: ...


@runtime_checkable
class SampledController(Protocol):
    """A controller that is asked at sample times only: ``sample(t, state) -> u`` (trajectory LQR, MPC).

    It needs the time, or solves a problem at each sample, so it has no CasADi law and runs only in a
    sampled-data loop (``simulate(..., sample_time=dt)``), which holds its input between samples.  Besides
    ``sample`` it names itself (``name``), its plant (``plant``, a :class:`Plant`) and the commanded value of
    the plant's track coordinate (``x_ref``) that statuses and metrics measure against.

    Examples
    --------
    >>> class Hold:
    ...     name, x_ref = "hold", 0.0
    ...     def sample(self, t, state):
    ...         return 0.0
    >>> isinstance(Hold(), SampledController), isinstance(Unified(), SampledController)
    (True, False)
    """

    name: str
    x_ref: float

    def sample(self, t: float, state: np.ndarray) -> float: ...


def is_sampled_only(value: object) -> bool:
    """Whether ``value`` is a :class:`SampledController` and not a :class:`Controller` (it has no law)."""
    if not callable(getattr(value, "sample", None)):  # most controllers: skip the protocol checks (~40 us a call)
        return False
    return isinstance(value, SampledController) and not isinstance(value, Controller)


def check_controller(value: object, name: str = "controller") -> Controller:
    """``value`` if it implements the controller protocol, else TypeError naming the argument.

    Parameters
    ----------
    value : object
        What the caller passed.
    name : str
        The argument's name, for the message.

    Returns
    -------
    Controller

    Raises
    ------
    TypeError
        If ``value`` is not a controller (for example a Params passed in its place).

    Examples
    --------
    >>> check_controller(Unified()).name
    'unified'
    >>> check_controller(Params())
    Traceback (most recent call last):
    ...
    pendulum.errors.InputTypeError: controller must be a controller (pendulum.Unified, \
pendulum.CasadiController, ...), got Params
    """
    if type(value) in _CONFORMING:  # the runtime Protocol check costs ~15 us: once per class of ours
        return value
    if isinstance(value, Params) or not isinstance(value, Controller):
        remedy = ""
        if callable(value) and not isinstance(value, type):
            remedy = (
                "; a Python function cannot be compiled: write the law with CasADi symbols, e.g. "
                "x, k, p = ca.SX.sym('x', 4), ca.SX.sym('k', 4), ca.SX.sym('p', 6); "
                "pendulum.CasadiController(ca.Function('law', [x, k, p], [k.T @ x]), gains)"
            )
        elif isinstance(value, (np.ndarray, list, tuple)):
            remedy = (
                "; for linear state feedback u = -K (x - [x_ref, 0, 0, 0]) use pendulum.LinearFeedback(K, x_ref=0.0)"
            )
        raise InputTypeError(
            f"{name} must be a controller (pendulum.Unified, pendulum.CasadiController, ...), "
            f"got {type(value).__name__}{remedy}"
        )
    if type(value).__module__.startswith("pendulum."):
        _CONFORMING.add(type(value))  # the package's classes define every member on every instance
    return value


_CONFORMING: set[type] = set()


def controller_plant(controller: Controller) -> Plant:
    """The plant a controller is written for: its ``plant`` member, else the cart-pole's.

    Examples
    --------
    >>> controller_plant(Unified()).name
    'cartpole'
    """
    owner = getattr(controller, "plant", None)
    if owner is None:
        return _cartpole()
    if not isinstance(owner, Plant):
        raise InputTypeError(f"controller.plant must be a pendulum Plant, got {type(owner).__name__}")
    return owner


def _cartpole() -> Plant:
    """The cart-pole's Plant (looked up once)."""
    global _CARTPOLE_PLANT
    if _CARTPOLE_PLANT is None:
        _CARTPOLE_PLANT = _plant_named("cartpole")
    return _CARTPOLE_PLANT


_CARTPOLE_PLANT: Plant | None = None


def reference_gain(controller: Controller) -> str | None:
    """The name of the gain that holds the commanded track coordinate, or None where no gain does.

    ``"x_ref"``, else the plant's track coordinate followed by ``_ref`` (``"phi_ref"`` for a law on the Furuta
    pendulum, whose track is its arm angle).

    Examples
    --------
    >>> reference_gain(Unified())
    'x_ref'
    """
    names = controller.gain_names
    if "x_ref" in names:
        return "x_ref"
    own = f"{controller_plant(controller).track}_ref"
    return own if own in names else None


def check_plants_match(controller: Controller, params) -> Plant:
    """The plant of ``params`` if ``controller`` is written for it; else a TypeError that names both plants."""
    if type(params) is Params and getattr(controller, "plant", None) is None:  # the cart-pole's, at once
        return _cartpole()
    owner, wanted = plant_of(params), controller_plant(controller)
    if owner is not wanted:
        raise InputTypeError(
            f"controller {controller.name!r} is written for the {wanted.name!r} plant, but params are the "
            f"{owner.name!r} plant's; build the controller for {owner.name!r} (e.g. pendulum.LQR(params=...)) or "
            f"pass pendulum.plant({wanted.name!r}).Params()"
        )
    return owner


@dataclass(frozen=True)
class Unified:
    """Gains of the unified state feedback, eq. (9) with the command of Section IV.

    ``u = k1 (x - x_ref) + k2 sin(theta) + (k3 - c thetadot^2) xdot + k4 thetadot``

    Defaults are the paper's gains (k1 = 2, k2 = 140, k3 = 6, k4 = 60, c = 3)
    with ``x_ref = 0`` (case 1).  Any finite values are accepted, so that
    gain regions can be explored on both sides of the stability boundary; the
    paper's design takes all gains positive.

    Parameters
    ----------
    k1 : float
        Cart position gain, N/m.
    k2 : float
        Gain on sin(theta), N.
    k3 : float
        Cart velocity gain, N s/m.
    k4 : float
        Angular velocity gain, N s/rad.
    c : float
        Coupled-dissipation coefficient, N s^3/(m rad^2).
    x_ref : float
        Commanded cart position, m.

    Raises
    ------
    ValueError
        If a value is not a finite real number (the message names the field).

    Examples
    --------
    >>> Unified().vector()  # [k1, k2, k3, k4, c, x_ref]: case 1
    array([  2., 140.,   6.,  60.,   3.,   0.])
    >>> Unified(x_ref=3.0) == Unified().with_gains([2, 140, 6, 60, 3, 3.0])  # case 2
    True
    """

    name: ClassVar[str] = "unified"
    gain_names: ClassVar[tuple[str, ...]] = GAIN_NAMES
    emitted: ClassVar[str | None] = "unified"

    k1: float = 2.0
    k2: float = 140.0
    k3: float = 6.0
    k4: float = 60.0
    c: float = 3.0
    x_ref: float = 0.0

    def __post_init__(self) -> None:
        for field in fields(self):
            object.__setattr__(self, field.name, real_number("Unified", field.name, getattr(self, field.name)))

    def vector(self) -> np.ndarray:
        """The gains as the vector ``[k1, k2, k3, k4, c, x_ref]`` the generated code takes."""
        return np.array(_GAINS_OF(self), dtype=float)

    def law(self) -> ca.Function:
        """The generated law (9), ``u_unified(state, gains, params) -> u``."""
        return casadi_function("u_unified")

    def with_gains(self, gains) -> Unified:
        """A :class:`Unified` with the gain vector ``gains`` ordered as :data:`GAIN_NAMES`."""
        values = finite_array("gains", gains, f"of shape ({len(GAIN_NAMES)},)")
        if values.shape != (len(GAIN_NAMES),):
            raise InputError(
                f"gains must have shape ({len(GAIN_NAMES)},) ordered {list(GAIN_NAMES)}, got {values.shape}"
            )
        return replace(self, **dict(zip(GAIN_NAMES, values.tolist(), strict=True)))


class CasadiController:
    """A control law of your own, given as a CasADi Function, behind the same seam as :class:`Unified`.

    Parameters
    ----------
    function : casadi.Function
        ``u = function(state, gains, params)`` with inputs of sizes 4 (``[x,
        theta, xdot, thetadot]``), k and 6 (``[M, m, l, g, beta, J]``) and one
        scalar output, the force on the cart in N.  SX or MX (an MX Function
        is expanded to SX, so it must be expandable).  ``if_else``, ``fmin``,
        ``fmax`` and the like are welcome: the simulators integrate them.
    gains : sequence of float
        The k gain values.
    gain_names : sequence of str, optional
        Names of the gains (default ``gain0, gain1, ...``).  A gain named
        ``"x_ref"`` (or ``"<track>_ref"`` after the plant's track coordinate,
        e.g. ``"phi_ref"``) is taken as the commanded cart position.
    x_ref : float, optional
        Commanded cart position, m, when no gain is so named (default 0).
    name : str, optional
        Identifier of the law (default: the Function's name).
    plant : Plant or str, optional
        The plant the law is written for (default the cart-pole): ``state`` and ``params`` are then that
        plant's (:attr:`pendulum.model.Plant.state_names`, :attr:`~pendulum.model.Plant.parameters`), the
        output its input (a force or a torque), and ``x_ref`` the commanded value of its track coordinate.

    Raises
    ------
    TypeError
        If ``function`` is not a casadi.Function.
    ValueError
        If its inputs or output have the wrong sizes, the gains are not k finite
        numbers, or the names do not match.

    Examples
    --------
    A linear state feedback about upright, ``u = -K (x - [x_ref, 0, 0, 0])``:

    >>> import casadi as ca
    >>> state, K, params = ca.SX.sym("state", 4), ca.SX.sym("K", 4), ca.SX.sym("params", 6)
    >>> law = ca.Function("lqr", [state, K, params], [-ca.dot(K, state)])
    >>> controller = CasadiController(law, [-1.0, -40.0, -2.0, -8.0])
    >>> controller.gain_names, controller.emitted
    (('gain0', 'gain1', 'gain2', 'gain3'), None)
    """

    emitted = None

    def __init__(
        self,
        function: ca.Function,
        gains: Sequence[float],
        *,
        gain_names: Sequence[str] | None = None,
        x_ref: float | None = None,
        name: str | None = None,
        plant: Plant | str | None = None,
    ) -> None:
        owner = _plant_named("cartpole" if plant is None else plant) if not isinstance(plant, Plant) else plant
        if not isinstance(function, ca.Function):
            raise InputTypeError(f"function must be a casadi.Function, got {type(function).__name__}")
        if function.n_in() != 3 or function.n_out() < 1:
            raise InputError(
                f"function must map (state, gains, params) to u; {function.name()} has "
                f"{function.n_in()} inputs and {function.n_out()} outputs"
            )
        state_size, param_size = owner.n_states, len(owner.parameters)
        sizes = [function.size_in(i) for i in range(3)]
        if sizes[0] != (state_size, 1) or sizes[2] != (param_size, 1) or sizes[1][1] != 1:
            raise InputError(
                f"function inputs must be column vectors of sizes {state_size}, k and {param_size} "
                f"(state, gains, params of the {owner.name!r} plant); {function.name()} has {sizes}"
            )
        if function.size_out(0) != (1, 1):
            raise InputError(f"function output must be the scalar force u, got shape {function.size_out(0)}")
        if function.is_a("MXFunction"):
            function = function.expand()  # SX: the closed loop is composed and code-generated as one graph
        values = finite_array("gains", gains, f"of shape ({sizes[1][0]},)")
        if values.shape != (sizes[1][0],):
            raise InputError(f"gains must be {sizes[1][0]} numbers for {function.name()}, got shape {values.shape}")
        names = tuple(f"gain{i}" for i in range(values.size)) if gain_names is None else tuple(gain_names)
        if len(names) != values.size or len(set(names)) != len(names) or not all(isinstance(n, str) for n in names):
            raise InputError(f"gain_names must be {values.size} distinct strings, got {gain_names!r}")
        reference = "x_ref" if "x_ref" in names else f"{owner.track}_ref" if f"{owner.track}_ref" in names else None
        if x_ref is not None and reference is not None:
            raise InputError(f"{reference} is one of the gains; give it there, not as x_ref=")
        self._reference = reference
        self._function = function
        self._gains = values
        self.plant = owner
        self.gain_names = names
        self.name = name or function.name()
        if not self.name.isidentifier():
            raise InputError(f"name must be an identifier, got {self.name!r}")
        self._x_ref = real_number("CasadiController", "x_ref", 0.0 if x_ref is None else x_ref)

    @property
    def x_ref(self) -> float:
        """Commanded cart position, m (the gain named ``x_ref`` or ``<track>_ref`` where there is one)."""
        if self._reference is not None:
            return float(self._gains[self.gain_names.index(self._reference)])
        return self._x_ref

    def vector(self) -> np.ndarray:
        """The gains as a vector, ordered like :attr:`gain_names`."""
        return self._gains.copy()

    def law(self) -> ca.Function:
        """The law ``(state, gains, params) -> u`` as given (MX expanded to SX)."""
        return self._function

    def with_gains(self, gains) -> CasadiController:
        """The same law with the gain vector ``gains``."""
        x_ref = None if self._reference is not None else self._x_ref
        return CasadiController(
            self._function, gains, gain_names=self.gain_names, x_ref=x_ref, name=self.name, plant=self.plant
        )

    def __repr__(self) -> str:
        values = ", ".join(f"{n}={v:g}" for n, v in zip(self.gain_names, self._gains, strict=True))
        return f"CasadiController({self.name}: {values})"


#: Gain names of :class:`LinearFeedback`: the four feedback gains, then the commanded cart position.
LINEAR_GAIN_NAMES = ("K_x", "K_theta", "K_xdot", "K_thetadot", "x_ref")


@lru_cache(maxsize=1)
def _linear_law() -> ca.Function:
    """``u = -K (x - [x_ref, 0, 0, 0])`` with gains ``[K, x_ref]``: built once, so every LinearFeedback shares
    one compiled library whatever its K."""
    state, gains, params = ca.SX.sym("state", 4), ca.SX.sym("gains", 5), ca.SX.sym("params", 6)
    error = state - ca.vertcat(gains[4], 0, 0, 0)
    return ca.Function("linear_feedback", [state, gains, params], [-ca.dot(gains[:4], error)])


class LinearFeedback(CasadiController):
    """Linear state feedback ``u = -K (x - [x_ref, 0, 0, 0])``, from plain gains (e.g. ``control.lqr``'s K).

    A :class:`CasadiController` of one shared CasADi law whose gains are ``K`` and ``x_ref``, so it
    runs through every simulator (compiled once for any K), batch (per-run rows of
    :data:`LINEAR_GAIN_NAMES`), study and eigenvalue analysis like the other laws.

    Parameters
    ----------
    K : array_like, shape (4,), (1, 4) or (4, 1)
        Gains on ``[x, theta, xdot, thetadot]``, with the sign convention of ``control.lqr``
        (``u = -K x``).
    x_ref : float
        Commanded cart position, m (default 0).

    Raises
    ------
    ValueError
        If ``K`` is not 4 finite numbers.

    Examples
    --------
    >>> import control, numpy as np, pendulum
    >>> A, B = pendulum.open_loop_linearization("up")
    >>> K, _, _ = control.lqr(A, B, np.diag([1.0, 10.0, 1.0, 1.0]), 0.1)
    >>> lqr = LinearFeedback(K, x_ref=0.5)
    >>> lqr.gain_names[-1], lqr.x_ref, bool(np.all(pendulum.eigenvalues([0.5, 0, 0, 0], controller=lqr).real < 0))
    ('x_ref', 0.5, True)
    """

    def __init__(self, K, *, x_ref: float = 0.0) -> None:
        gains = finite_array("K", K, "of shape (4,) or (1, 4)")
        if gains.size != len(STATE_NAMES) or (gains.ndim == 2 and 1 not in gains.shape) or gains.ndim > 2:
            raise InputError(
                f"K must be 4 gains on [{', '.join(STATE_NAMES)}] (shape (4,) or control.lqr's (1, 4)), "
                f"got shape {gains.shape}"
            )
        x_ref = real_number("LinearFeedback", "x_ref", x_ref)
        super().__init__(_linear_law(), [*gains.ravel(), x_ref], gain_names=LINEAR_GAIN_NAMES, name="linear_feedback")

    @property
    def K(self) -> np.ndarray:
        """The feedback gains, shape (4,)."""
        return self.vector()[:4]

    def with_gains(self, gains) -> LinearFeedback:
        """The same feedback with the gain vector ``gains`` (``[K, x_ref]``)."""
        values = finite_array("gains", gains, "of shape (5,)").ravel()
        if values.size != len(LINEAR_GAIN_NAMES):
            raise InputError(f"gains must be 5 numbers {', '.join(LINEAR_GAIN_NAMES)}, got shape {values.shape}")
        return LinearFeedback(values[:4], x_ref=values[4])

    def __repr__(self) -> str:
        return f"LinearFeedback(K=[{', '.join(f'{k:.6g}' for k in self.K)}], x_ref={self.x_ref:g})"


def gain_rows(controller: Controller, gains=None, *, complete: bool = True) -> tuple[np.ndarray, bool]:
    """Per-run gains as a (B, k) array for ``controller``, and whether a batch was given.

    The one parser of gain arrays: ``None`` means the controller's own gains;
    an array of shape (j,) or (B, j) with ``1 <= j <= k`` gives the first j
    gains of each run (in the order of ``controller.gain_names``) and takes the
    rest from ``controller``.

    Parameters
    ----------
    controller : Controller
        Supplies the gain order and the values of gains not given.
    gains : array_like, shape (j,) or (B, j), optional
        Per-run gains.
    complete : bool
        Fill columns j.. from the controller (default); False returns the
        validated (B, j) rows as given, for callers that fill them themselves.

    Returns
    -------
    rows : numpy.ndarray, shape (B, k), or (B, j) with ``complete=False``
    batched : bool
        True for a 2-D ``gains``.

    Raises
    ------
    TypeError
        If ``gains`` is a controller or a Params (pass those by keyword).
    ValueError
        For another shape, an empty batch, or non-finite values.

    Examples
    --------
    >>> rows, batched = gain_rows(Unified(), [[2.0, 140.0, 6.0, 60.0]])
    >>> rows, batched
    (array([[  2., 140.,   6.,  60.,   3.,   0.]]), True)
    """
    controller = check_controller(controller)
    base = np.asarray(controller.vector(), dtype=float)
    k = base.size
    if gains is None:
        return base[None, :].copy(), False
    if isinstance(gains, (Params, Controller)):
        raise InputTypeError(
            f"gains must be an array of gain values, got {type(gains).__name__}; "
            "pass a controller as controller= and a plant as params="
        )
    array = finite_array("gains", gains, f"of shape (j,) or (B, j) with j <= {k}")
    if array.ndim not in (1, 2) or array.size == 0 or not 1 <= array.shape[-1] <= k:
        raise InputError(
            f"gains must have shape (j,) or (B, j) with 1 <= j <= {k} (columns "
            f"{', '.join(controller.gain_names)}; the rest from the controller), got {array.shape}"
        )
    batched = array.ndim == 2
    array = np.atleast_2d(array)
    if array.shape[1] < k and complete:
        rest = np.broadcast_to(base[array.shape[1] :], (array.shape[0], k - array.shape[1]))
        array = np.concatenate([array, rest], axis=1)
    return np.ascontiguousarray(array), batched


def x_refs(controller: Controller, rows: np.ndarray) -> np.ndarray:
    """The commanded cart position of each gain row (B,): its :func:`reference_gain` column, else ``controller.x_ref``.

    Parameters
    ----------
    controller : Controller
        Whose gains the rows are.
    rows : numpy.ndarray, shape (B, k)
        Gain rows, as from :func:`gain_rows`.

    Returns
    -------
    numpy.ndarray, shape (B,)

    Examples
    --------
    >>> x_refs(Unified(), np.array([[2, 140, 6, 60, 3, 0.5]])).tolist()
    [0.5]
    """
    controller = check_controller(controller)
    reference = reference_gain(controller)
    if reference is not None:
        return rows[:, controller.gain_names.index(reference)].astype(float)
    return np.full(rows.shape[0], float(controller.x_ref))
