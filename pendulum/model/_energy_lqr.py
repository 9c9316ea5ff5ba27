"""The standard alternative to law (9): energy swing-up with an LQR catch, and python-control interop.

- :func:`statespace`: the open-loop linearisation that derive/ emitted, as a
  ``control.StateSpace``.
- :class:`EnergyLQR`: the emitted law ``u_energy_lqr`` (derive/controllers/energy_lqr.py)
  with its LQR designed by ``control.lqr`` on that linearisation.

python-control is imported when one of these is called, not with the package
(it takes about 2 s to import).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, ClassVar

import casadi as ca
import numpy as np

from pendulum._validate import finite_array, real_number
from pendulum._weights import input_weight, state_weight
from pendulum.errors import InputError
from pendulum.model._dynamics import OPEN_LOOP_EQUILIBRIA, open_loop_linearization
from pendulum.model._energy_plant import check_single_pendulum, energy_gain_names, energy_law, upper_triangle
from pendulum.model._functions import EMITTED_CONTROLLERS, STATE_NAMES, casadi_function
from pendulum.model._params import Params, check_params
from pendulum.model._plants import plant_of

if TYPE_CHECKING:
    import control

__all__ = ["ENERGY_LQR_GAIN_NAMES", "LQR_Q", "LQR_R", "EnergyLQR", "statespace"]

#: Order of the gain vector of ``u_energy_lqr``, as emitted by derive/.
ENERGY_LQR_GAIN_NAMES: tuple[str, ...] = tuple(EMITTED_CONTROLLERS["energy_lqr"]["gains"])

#: Default LQR state weight, Bryson's rule: 1 / (largest wanted deviation)^2 for a deviation of 1 m in x,
#: 0.32 rad in theta, 1 m/s in xdot and 1 rad/s in thetadot; units 1/m^2, 1/rad^2, s^2/m^2, s^2/rad^2.
LQR_Q: np.ndarray = np.diag([1.0, 10.0, 1.0, 1.0])
LQR_Q.flags.writeable = False

#: Default LQR input weight, Bryson's rule for a force of about 3.2 N: 1 / (3.16 N)^2 = 0.1 1/N^2.
LQR_R: float = 0.1


def statespace(*, params: Params = Params(), equilibrium: str = "up") -> control.StateSpace:
    """The open-loop linearisation at rest as a ``control.StateSpace`` (python-control).

    ``A`` and ``B`` are the emitted ``A_open_<equilibrium>``, ``B_open_<equilibrium>``
    (:func:`pendulum.open_loop_linearization`); the output is the full state
    (``C = I``, ``D = 0``).  States and outputs are named ``x, theta, xdot,
    thetadot``, the input ``F``.  Another plant's parameters
    (``pendulum.plant(name).Params()``) give that plant's linearisation
    (:meth:`pendulum.Plant.linearize`), named by its state and input.

    Parameters
    ----------
    params : Params
        The plant (the paper's cart-pole, or another plant's parameters).
    equilibrium : str
        ``"up"`` or ``"down"``; for another plant, a name of its ``equilibria``.
        Upright (theta = 0) or hanging (theta = pi), at rest with u = 0.

    Returns
    -------
    control.StateSpace

    Raises
    ------
    TypeError
        If ``params`` is not a Params.
    ValueError
        For another equilibrium.

    Examples
    --------
    >>> import numpy as np
    >>> sys = statespace(equilibrium="up")
    >>> sys.nstates, sys.ninputs, sys.noutputs
    (4, 1, 4)
    >>> bool(np.max(np.linalg.eigvals(sys.A).real) > 0)  # upright: open-loop unstable
    True
    """
    import control

    plant = plant_of(params)
    if plant.name == "cartpole":
        params = check_params(params)
        if equilibrium not in OPEN_LOOP_EQUILIBRIA:
            raise InputError(f"equilibrium must be one of {', '.join(OPEN_LOOP_EQUILIBRIA)}, got {equilibrium!r}")
        A, B = open_loop_linearization(equilibrium, params=params)
        names, input_name, name = STATE_NAMES, "F", f"cart_pole_{equilibrium}"
    else:
        A, B = plant.linearize(equilibrium, params)
        names, input_name, name = plant.state_names, plant.input_name, f"{plant.name}_{equilibrium}"
    n = len(names)
    return control.StateSpace(
        A, B, np.eye(n), np.zeros((n, 1)), inputs=[input_name], states=list(names), outputs=list(names), name=name
    )


def _weights(Q, R, names: tuple[str, ...] = STATE_NAMES) -> tuple[np.ndarray, float]:
    default = LQR_Q.copy() if len(names) == 4 else np.eye(len(names))
    Q = default if Q is None else state_weight(Q, names, diagonal=False)
    R = (
        LQR_R
        if R is None
        else input_weight(R, owner="EnergyLQR", what="force", meaning="the weight on the force, 1/N^2")
    )
    return Q, R


def _positive(name: str, value, *, allow_zero: bool = False) -> float:
    value = real_number("EnergyLQR", name, value)
    if value < 0 or (value == 0 and not allow_zero):
        raise InputError(f"EnergyLQR.{name} must be {'non-negative' if allow_zero else 'positive'}, got {value!r}")
    return value


class EnergyLQR:
    """Energy-based swing-up through collocated PFL, caught by an LQR: the standard alternative to law (9).

    Outside the catch region the force ``F`` makes the cart acceleration
    (collocated partial feedback linearisation, solved from the
    Euler-Lagrange equations in derive/)

        ``xddot = k_E thetadot cos(theta) (E_p - E_up) - k_x (x - x_ref) - k_v xdot``

    with ``E_p = (J + m l^2) thetadot^2 / 2 + m g l (cos(theta) - 1)`` the
    pendulum's own energy (the plant's energy with the cart at rest) and
    ``E_up = 0`` its value upright at rest (Astrom & Furuta 2000; Tedrake,
    *Underactuated Robotics*, ch. 3).  Inside it, ``u = -K e`` with
    ``e = [x - x_ref, wrap(theta), xdot, thetadot]``, where ``K, P`` are
    ``control.lqr`` on the emitted upright linearisation of ``params``.  The
    catch region is the level set ``e^T P e < rho`` of the LQR's cost-to-go
    through the state tilted ``theta_catch`` at rest at ``x_ref``:
    ``rho = P[1, 1] theta_catch^2``.  Where the LQR makes ``e^T P e``
    decrease on its boundary (checked for the defaults by
    tests/test_energy_lqr.py on 100,000 boundary points), the region is
    positively invariant: entered once, never left.

    The PFL force uses the plant it is simulated on (the ``params`` the
    simulator passes to the law); ``K`` and ``P`` are designed for ``params``.

    **Another plant with one pendulum angle** (the Furuta pendulum): give its params, and the same law
    is composed in CasADi from that plant's model (:mod:`pendulum.model._energy_plant`): the track
    coordinate (the arm) takes the place of ``x``, the pump's sign follows the plant's coupling, and
    ``Q`` (default ``diag(1, 10, 1, 1)`` for four states, else the identity), ``K``, ``P`` are in its
    state order (:attr:`gain_names`).  Built for the cart-pole that way, it is the emitted law.

    Parameters
    ----------
    params : Params
        The plant the LQR is designed for (default: the paper's); another plant's params (one pendulum
        angle) make the controller that plant's.
    Q : array_like, shape (4, 4), optional
        LQR state weight, symmetric positive semidefinite, in the state order
        (default :data:`LQR_Q`, ``diag(1, 10, 1, 1)``).
    R : float, optional
        LQR weight on the force, 1/N^2, positive (default :data:`LQR_R`, 0.1).
    k_E : float
        Energy gain, m/(s rad J): cart acceleration per unit of
        ``thetadot cos(theta) (E_p - E_up)`` (> 0; default 1).
    k_x : float
        Cart position gain of the swing-up, 1/s^2 (>= 0; default 1).
    k_v : float
        Cart velocity gain of the swing-up, 1/s (>= 0; default 2: with
        ``k_x = 1``, a critically damped cart at 1 rad/s).
    x_ref : float
        Commanded cart position, m (default 0).
    theta_catch : float
        Size of the catch region, rad: the tilt at rest at ``x_ref`` on its
        boundary (0 < theta_catch < pi/2; default 0.3).

    Attributes
    ----------
    K : numpy.ndarray, shape (1, 4)
        LQR gain, ``u = -K e`` (state order ``[x, theta, xdot, thetadot]``), N per unit.
    P : numpy.ndarray, shape (4, 4)
        Riccati solution (the cost-to-go ``e^T P e``).
    rho : float
        Catch level of ``e^T P e``.
    Q, R
        The weights (None for a controller made by :meth:`with_gains` with
        another K or P).

    Raises
    ------
    TypeError
        If ``params`` is not a Params.
    ValueError
        For a gain out of its range, a Q or R that is not a valid weight
        (the message names it), or weights so extreme that the Riccati
        equation has no finite solution in float64 (the message names Q and R).

    Examples
    --------
    >>> ctrl = EnergyLQR()
    >>> ctrl.K.round(3)
    array([[ -3.162, -59.867,  -5.996, -10.777]])
    >>> ctrl.name, ctrl.x_ref, len(ctrl.vector())
    ('energy_lqr', 0.0, 19)

    The Furuta pendulum from hanging, under a torque limit of 0.1 N m (its energy scale is ~1e-2 J, so
    ``k_E`` is ~1e4 times the cart-pole's):

    >>> import numpy as np, pendulum
    >>> furuta = pendulum.plant("furuta")
    >>> swing = EnergyLQR(params=furuta.Params(), k_E=3e4, R=50.0)
    >>> run = pendulum.simulate([0, np.pi - 0.01, 0, 0], 15.0, params=furuta.Params(), controller=swing, u_max=0.1)
    >>> run.status, bool(run.metrics().swing_up_time < 1.0)
    ('converged', True)
    """

    name: ClassVar[str] = "energy_lqr"
    gain_names: ClassVar[tuple[str, ...]] = ENERGY_LQR_GAIN_NAMES
    emitted: ClassVar[str | None] = None  # a switching law: no closed-loop polynomials are emitted

    def __init__(
        self,
        *,
        params: Params = Params(),
        Q=None,
        R: float | None = None,
        k_E: float = 1.0,
        k_x: float = 1.0,
        k_v: float = 2.0,
        x_ref: float = 0.0,
        theta_catch: float = 0.3,
    ) -> None:
        import control

        owner = plant_of(params)
        self.params, self.plant = params, owner
        self._angle = check_single_pendulum(owner) if owner.name != "cartpole" else STATE_NAMES.index("theta")
        if owner.name != "cartpole":
            self.gain_names = energy_gain_names(owner)
        else:
            self.params = check_params(params)
        self.Q, self.R = _weights(Q, R, owner.state_names)
        self.k_E = _positive("k_E", k_E)
        self.k_x = _positive("k_x", k_x, allow_zero=True)
        self.k_v = _positive("k_v", k_v, allow_zero=True)
        self.x_ref = real_number("EnergyLQR", "x_ref", x_ref)
        self.theta_catch = _positive("theta_catch", theta_catch)
        if self.theta_catch >= math.pi / 2:
            raise InputError(
                f"EnergyLQR.theta_catch must be below pi/2 (the pendulum is uncontrollable at horizontal), "
                f"got {self.theta_catch!r}"
            )
        if owner.name == "cartpole":
            A, B = open_loop_linearization("up", params=self.params)
        else:
            A, B = owner.linearize(owner.upright, self.params)
        try:
            with np.errstate(invalid="ignore", over="ignore", divide="ignore"):  # SciPy's solver on extreme weights
                K, P, _ = control.lqr(A, B, self.Q, self.R)
        except np.linalg.LinAlgError as error:
            diagonal = np.array_equal(self.Q, np.diag(np.diag(self.Q)))
            weights = f"Q = diag({np.diag(self.Q).tolist()})" if diagonal else f"Q = {self.Q.tolist()}"
            raise InputError(
                f"EnergyLQR: the Riccati equation of the LQR has no finite solution for {weights}, R = {self.R!r} "
                f"({error}); use weights within a few orders of magnitude of each other"
            ) from None
        if not (np.all(np.isfinite(K)) and np.all(np.isfinite(P))):
            raise InputError(
                f"EnergyLQR: the LQR gain overflows for Q = {self.Q.tolist()}, R = {self.R!r}; "
                "use weights within a few orders of magnitude of each other"
            )
        n = owner.n_states
        self.K = np.asarray(K, dtype=float).reshape(1, n)
        self.P = np.asarray(P, dtype=float)
        self.rho = float(self.P[self._angle, self._angle] * self.theta_catch**2)

    def vector(self) -> np.ndarray:
        """The gains ``[k_E, k_x, k_v, x_ref, K (4), P11, P12, ..., P44 (upper triangle), rho]``."""
        upper = [self.P[i, j] for i, j in upper_triangle(self.P.shape[0])]
        return np.array([self.k_E, self.k_x, self.k_v, self.x_ref, *self.K[0], *upper, self.rho], dtype=float)

    def law(self) -> ca.Function:
        """The generated law, ``u_energy_lqr(state, gains, params) -> u`` (another plant's: composed from its
        model, :func:`pendulum.model._energy_plant.energy_law`)."""
        if self.plant.name != "cartpole":
            return energy_law(self.plant)
        return casadi_function("u_energy_lqr")

    def with_gains(self, gains) -> EnergyLQR:
        """The same law with the gain vector ``gains`` ordered as :data:`ENERGY_LQR_GAIN_NAMES`.

        K, P and rho are taken from the vector as given; where they differ from
        this controller's, ``Q`` and ``R`` of the result are None (the vector is
        no longer their LQR).
        """
        n = len(self.gain_names)
        values = finite_array("gains", gains, f"of shape ({n},)")
        if values.shape != (n,):
            raise InputError(f"gains must have shape ({n},) ordered {list(self.gain_names)}, got {values.shape}")
        out = object.__new__(EnergyLQR)
        out.params, out.plant, out._angle = self.params, self.plant, self._angle
        if "gain_names" in self.__dict__:
            out.gain_names = self.gain_names
        size = self.K.shape[1]
        out.k_E = _positive("k_E", values[0])
        out.k_x = _positive("k_x", values[1], allow_zero=True)
        out.k_v = _positive("k_v", values[2], allow_zero=True)
        out.x_ref = float(values[3])
        out.K = values[4 : 4 + size].reshape(1, size).copy()
        P = np.empty((size, size))
        for value, (i, j) in zip(values[4 + size : -1], upper_triangle(size), strict=True):
            P[i, j] = P[j, i] = value
        out.P = P
        out.rho = _positive("rho", values[-1])
        a = self._angle
        out.theta_catch = math.sqrt(out.rho / P[a, a]) if P[a, a] > 0 else math.nan
        same_design = np.array_equal(out.K, self.K) and np.array_equal(out.P, self.P)
        out.Q, out.R = (self.Q, self.R) if same_design and self.Q is not None else (None, None)
        return out

    def __repr__(self) -> str:
        K = ", ".join(f"{k:.4g}" for k in self.K[0])
        return (
            f"EnergyLQR(k_E={self.k_E:g}, k_x={self.k_x:g}, k_v={self.k_v:g}, x_ref={self.x_ref:g}, "
            f"theta_catch={self.theta_catch:g}, K=[{K}], rho={self.rho:.4g})"
        )
