"""A plant as the runtime knows it: built from its generated module (``generated/plants/<name>.py``).

Nothing here names a plant's symbols: the state, the input, the parameters with their units, defaults and
rules, the equilibria and the dynamics all come from the module derive/ emitted for the plant.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, fields, make_dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from pendulum._validate import real_number
from pendulum.errors import InputError, InputTypeError

__all__ = ["Parameter", "Plant", "Roles", "load_generated_plant"]


@dataclass(frozen=True)
class Parameter:
    """One parameter of a plant: name, unit, default, rule (``"positive"`` or ``"nonnegative"``) and meaning.

    Examples
    --------
    >>> import pendulum
    >>> first = pendulum.plant("furuta").parameters[0]
    >>> first.name, first.unit, first.rule
    ('m_p', 'kg', 'positive')
    """

    name: str
    unit: str
    default: float
    rule: str
    meaning: str


@dataclass(frozen=True)
class Roles:
    """Where a run's measures are read in a plant's state: the track coordinate and the pendulum angles.

    A run's status and metrics are the cart-pole's, read through these indices: ``x`` is the track coordinate
    (the cart, or the Furuta arm), ``theta`` the pendulum angles (every angle but the track, measured from the
    upright configuration and wrapped), ``xdot`` and ``thetadot`` their rates.

    Examples
    --------
    >>> import pendulum
    >>> pendulum.plant("double_cartpole").roles
    Roles(n=6, track=0, track_rate=3, angles=(1, 2), rates=(4, 5), upright=(0.0, 0.0))
    """

    n: int
    track: int
    track_rate: int
    angles: tuple[int, ...]
    rates: tuple[int, ...]
    upright: tuple[float, ...]


class Plant:
    """One mechanical plant with one input, from its generated module.

    Attributes
    ----------
    name : str
    summary : str
    state_names : tuple of str
        The state, ``[q, qdot]``.
    input_name, input_unit : str
    parameters : tuple of Parameter
        In the order of the ``params`` vector of the generated code.
    Params : type
        A frozen dataclass of the parameters (each checked by its rule); ``Params().vector()`` is the
        ``params`` vector; ``Params.plant`` is this plant.
    equilibria : dict
        Name -> the state at rest (velocities zero, input zero) of each equilibrium.
    angles : tuple of str
        The coordinates that are angles.
    upright : str
        The equilibrium the plant is balanced at.
    track : str
        The coordinate a limit bounds and runs are measured along (``x_max``, ``x_ref``): the cart's position,
        the Furuta arm's angle.
    roles : Roles
        The indices of the track coordinate and the pendulum angles in the state.

    Examples
    --------
    >>> import pendulum
    >>> double = pendulum.plant("double_cartpole")
    >>> double.state_names
    ('x', 'theta1', 'theta2', 'xdot', 'theta1dot', 'theta2dot')
    >>> A, B = double.linearize("up")
    >>> A.shape, B.shape, bool(double.open_loop_eigenvalues("up").real.max() > 0)
    ((6, 6), (6, 1), True)
    """

    def __init__(self, module, params_class: type | None = None) -> None:
        self._module = module
        self.name: str = module.NAME
        self.summary: str = module.SUMMARY
        self.state_names: tuple[str, ...] = tuple(module.STATE_NAMES)
        self.input_name: str = module.INPUT_NAME
        self.input_unit: str = module.INPUT_UNIT
        self.angles: tuple[str, ...] = tuple(module.ANGLES)
        self.upright: str = module.UPRIGHT
        self.track: str = getattr(module, "TRACK", self.state_names[0])
        self.source: str = module.SOURCE
        self.parameters = tuple(Parameter(*row) for row in module.PARAMETERS)
        self.equilibria = {name: np.array(point, dtype=float) for name, point in module.EQUILIBRIA.items()}
        for point in self.equilibria.values():
            point.flags.writeable = False
        if params_class is not None and not _fields_match(params_class, self.parameters):
            raise RuntimeError(f"{params_class.__name__} does not hold the {self.name!r} plant's parameters")  # a bug
        self.Params = params_class if params_class is not None else _params_class(self)
        self.Params.plant = self

    def __repr__(self) -> str:
        return f"<plant {self.name!r}: {self.summary}; state [{', '.join(self.state_names)}], input {self.input_name}>"

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @cached_property
    def roles(self) -> Roles:
        n = self.n_states // 2
        track = self.state_names.index(self.track)
        angles = tuple(i for i, name in enumerate(self.state_names[:n]) if name in self.angles and i != track)
        upright = self.equilibria[self.upright]
        return Roles(
            n=self.n_states, track=track, track_rate=track + n, angles=angles, rates=tuple(i + n for i in angles),
            upright=tuple(float(upright[i]) for i in angles),
        )  # fmt: skip

    @cached_property
    def dynamics_function(self) -> ca.Function:
        """``f(state, u, params) -> state_dot``: ``[qdot, D(q)^-1 forcing]`` (CasADi's solve, no explicit inverse)."""
        n = self.n_states // 2
        state = ca.SX.sym("state", self.n_states)
        u = ca.SX.sym("u", 1)
        params = ca.SX.sym("params", len(self.parameters))
        D = self.mass_matrix_function(state, params)
        rhs = self.forcing_function(state, u, params)
        qddot = ca.solve(D, rhs)
        return ca.Function(
            f"f_{self.name}", [state, u, params], [ca.vertcat(state[n:], qddot)], ["state", "u", "params"],
            ["state_dot"],
        )  # fmt: skip

    @cached_property
    def mass_matrix_function(self) -> ca.Function:
        """``mass_matrix(state, params) -> D``, the generated mass matrix of ``D(q) qddot = forcing``."""
        return self._module.mass_matrix()

    @cached_property
    def forcing_function(self) -> ca.Function:
        """``forcing(state, u, params) -> forcing``, the generated right-hand side of ``D(q) qddot = forcing``."""
        return self._module.forcing()

    @cached_property
    def energy_function(self) -> ca.Function:
        """``energy(state, params) -> E`` (zero at the upright equilibrium)."""
        return self._module.energy()

    @cached_property
    def _jacobians(self) -> ca.Function:
        f = self.dynamics_function
        state, u, params = (ca.SX.sym(n, f.size1_in(i)) for i, n in enumerate(("state", "u", "params")))
        out = f(state, u, params)
        return ca.Function(
            f"AB_{self.name}", [state, u, params], [ca.jacobian(out, state), ca.jacobian(out, u)],
            ["state", "u", "params"], ["A", "B"],
        )  # fmt: skip

    def check_params(self, params, owner: str = "params"):
        """``params`` if it is this plant's Params; else a TypeError that names both plants."""
        if isinstance(params, self.Params):
            return params
        other = getattr(type(params), "plant", None)
        if isinstance(other, Plant):
            raise InputTypeError(
                f"{owner} are the {other.name!r} plant's; this is the {self.name!r} plant "
                f"(use pendulum.plant({self.name!r}).Params)"
            )
        raise InputTypeError(f"{owner} must be pendulum.plant({self.name!r}).Params, got {type(params).__name__}")

    def check_state(self, state, name: str = "state") -> np.ndarray:
        """``state`` as a finite float array (n_states,), else a ValueError that names the plant and the sizes."""
        try:
            array = np.array(state, dtype=float)
        except (TypeError, ValueError) as error:
            raise InputError(
                f"{name} must be {self.n_states} real numbers for the {self.name!r} plant: {error}"
            ) from None
        if array.shape != (self.n_states,):
            raise InputError(
                f"{name} has shape {array.shape}; the {self.name!r} plant's state is {self.n_states} numbers "
                f"[{', '.join(self.state_names)}]"
            )
        if not np.isfinite(array).all():
            raise InputError(f"{name} contains NaN or infinite values")
        return array

    def param_rows(self, value, name: str = "plants") -> np.ndarray:
        """Per-run parameters of this plant as a (B, p) array ordered as :attr:`parameters`, each checked by its
        rule (the row and the parameter named)."""
        from pendulum._validate import named_rows

        array = named_rows(name, value, tuple(p.name for p in self.parameters))
        for k, parameter in enumerate(self.parameters):
            bad = array[:, k] <= 0 if parameter.rule == "positive" else array[:, k] < 0
            if bad.any():
                row, kind = int(np.argmax(bad)), "positive" if parameter.rule == "positive" else "non-negative"
                raise InputError(f"{name}[{row}] {parameter.name} must be {kind}, got {float(array[row, k])!r}")
        return array

    def equilibrium(self, which: str) -> np.ndarray:
        """The state of the named equilibrium; an InputError lists the names."""
        if which not in self.equilibria:
            raise InputError(
                f"the {self.name!r} plant has no equilibrium {which!r}; it has {', '.join(map(repr, self.equilibria))}"
            )
        return self.equilibria[which]

    def linearize(self, equilibrium: str = "up", params=None) -> tuple[np.ndarray, np.ndarray]:
        """The open-loop Jacobians ``A = df/dstate`` and ``B = df/du`` at an equilibrium, u = 0.

        Parameters
        ----------
        equilibrium : str
            A name of :attr:`equilibria`.
        params : Params, optional
            This plant's parameters (default: its defaults).

        Returns
        -------
        A : numpy.ndarray, shape (n, n)
        B : numpy.ndarray, shape (n, 1)
        """
        params = self.Params() if params is None else self.check_params(params)
        A, B = self._jacobians(self.equilibrium(equilibrium), 0.0, params.vector())
        return np.array(A.full()), np.array(B.full())

    def open_loop_eigenvalues(self, equilibrium: str = "up", params=None) -> np.ndarray:
        """Eigenvalues of A at an equilibrium, sorted by real part then imaginary part."""
        A, _ = self.linearize(equilibrium, params)
        eig = np.linalg.eigvals(A)
        return eig[np.lexsort((eig.imag, eig.real))]


def _params_class(plant: Plant) -> type:
    """A frozen dataclass of the plant's parameters, each checked by its rule, with ``vector()``."""
    names = tuple(p.name for p in plant.parameters)

    def __post_init__(self) -> None:
        label = type(self).__name__
        for parameter in plant.parameters:
            value = real_number(label, parameter.name, getattr(self, parameter.name))
            if parameter.rule == "positive" and not value > 0:
                raise InputError(f"{label}.{parameter.name} must be positive ({parameter.meaning}), got {value!r}")
            if parameter.rule == "nonnegative" and value < 0:
                raise InputError(f"{label}.{parameter.name} must be non-negative ({parameter.meaning}), got {value!r}")
            object.__setattr__(self, parameter.name, value)

    def vector(self) -> np.ndarray:
        return np.array([getattr(self, name) for name in names], dtype=float)

    rule = {"positive": "> 0", "nonnegative": ">= 0"}
    doc = f"Parameters of the {plant.name!r} plant ({plant.summary}).\n\n" + "\n".join(
        f"{p.name} : float\n    {p.meaning}, {p.unit} ({rule[p.rule]}; default {p.default:g})."
        for p in plant.parameters
    )
    cls = make_dataclass(
        _class_name(plant.name), [(p.name, float, p.default) for p in plant.parameters], frozen=True,
        namespace={"__post_init__": __post_init__, "vector": vector, "__doc__": doc},
    )  # fmt: skip
    cls.__module__ = "pendulum.model"
    return cls


def _class_name(name: str) -> str:
    return "".join(part.capitalize() for part in name.split("_")) + "Params"


def load_generated_plant(name: str, params_class: type | None = None) -> Plant:
    """The Plant of ``generated/plants/<name>.py`` (with ``params_class`` as its Params, if it has exactly the
    plant's parameters in order, with its defaults: the cart-pole's pendulum.Params)."""
    return Plant(importlib.import_module(f"pendulum.generated.plants.{name}"), params_class)


def _fields_match(params_class: type, parameters: tuple[Parameter, ...]) -> bool:
    """Whether an existing Params class has exactly these parameters, in order, with their defaults."""
    declared = [(f.name, f.default) for f in fields(params_class)]
    expected = [(p.name, p.default) for p in parameters]
    return [n for n, _ in declared] == [n for n, _ in expected] and all(
        d is None or math.isclose(float(d), e, rel_tol=1e-12) for (_, d), (_, e) in zip(declared, expected, strict=True)
    )
