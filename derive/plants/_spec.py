"""What a plant is, as a specification: coordinates, parameters, energies, dissipation, input, equilibria.

A specification holds what defines a mechanical plant and nothing that follows from it.  The derivation
(:mod:`derive.plants._derive`) is generic over it: the Euler-Lagrange equations, the mass matrix and the
forcing of ``D(q) qddot = forcing(q, qdot, u)``, the energy and the state space all follow from the fields
below, and nothing outside a plant's own module names its symbols.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

#: The rules a parameter can follow (checked by the runtime's Params).
RULES = ("positive", "nonnegative")


@dataclass(frozen=True)
class Parameter:
    """One physical parameter: its symbol, unit, default value, rule and meaning."""

    symbol: sp.Symbol
    unit: str
    default: float
    rule: str
    meaning: str

    def __post_init__(self) -> None:
        if self.rule not in RULES:
            raise ValueError(f"parameter {self.symbol}: rule {self.rule!r} is not one of {RULES}")


@dataclass(frozen=True, eq=False)  # (hashed by identity: the derivations are cached per plant)
class PlantSpec:
    """A mechanical plant with one input.

    Attributes
    ----------
    name : str
        The plant's name (``pendulum.plant(name)``; the generated module ``generated/plants/<name>.py``).
    summary : str
        One line.
    coordinates, velocities : tuple of sympy.Symbol
        The generalised coordinates q and their rates; the state is ``[q, qdot]``.
    angles : tuple of sympy.Symbol
        The coordinates that are angles (radians, wrapped by the runtime where it classifies states).
    parameters : tuple of Parameter
        In the order of the generated ``params`` vector.
    kinetic, potential, dissipation : sympy.Expr
        Kinetic energy T(q, qdot), potential V(q) and the Rayleigh function R(qdot) (its gradient in qdot is
        the friction force).
    input : sympy.Symbol
        The input u; ``input_unit`` its unit, ``input_meaning`` what it is.
    input_force : tuple of sympy.Expr
        The generalised force of the input on each coordinate.
    equilibria : dict
        Name -> the coordinates q at rest (velocities zero, u = 0) of each named equilibrium.
    track : sympy.Symbol, optional
        The coordinate a limit can bound (a cart's track, an arm's travel) and runs are measured along: the
        cart position where there is a cart; default the first coordinate.
    upright : str
        The equilibrium the plant is stabilised at.
    source : str
        Where the default parameters come from.
    """

    name: str
    summary: str
    coordinates: tuple[sp.Symbol, ...]
    velocities: tuple[sp.Symbol, ...]
    angles: tuple[sp.Symbol, ...]
    parameters: tuple[Parameter, ...]
    kinetic: sp.Expr
    potential: sp.Expr
    dissipation: sp.Expr
    input: sp.Symbol
    input_unit: str
    input_meaning: str
    input_force: tuple[sp.Expr, ...]
    equilibria: dict[str, tuple[sp.Expr, ...]] = field(default_factory=dict)
    upright: str = "up"
    source: str = ""
    track: sp.Symbol | None = None

    def __post_init__(self) -> None:
        n = len(self.coordinates)
        if len(self.velocities) != n or len(self.input_force) != n:
            raise ValueError(f"plant {self.name}: coordinates, velocities and input_force differ in length")
        if not set(self.angles) <= set(self.coordinates):
            raise ValueError(f"plant {self.name}: every angle must be a coordinate")
        if self.track is None:
            object.__setattr__(self, "track", self.coordinates[0])
        if self.track not in self.coordinates:
            raise ValueError(f"plant {self.name}: the track {self.track} is not a coordinate")
        if self.upright not in self.equilibria:
            raise ValueError(f"plant {self.name}: the upright equilibrium {self.upright!r} is not among its equilibria")
        for which, point in self.equilibria.items():
            if len(point) != n:
                raise ValueError(f"plant {self.name}: equilibrium {which!r} has {len(point)} coordinates, not {n}")

    @property
    def state(self) -> tuple[sp.Symbol, ...]:
        return self.coordinates + self.velocities

    @property
    def parameter_symbols(self) -> tuple[sp.Symbol, ...]:
        return tuple(p.symbol for p in self.parameters)


def planar_speed2(position: tuple[sp.Expr, ...], coordinates, velocities) -> sp.Expr:
    """|d position / dt|^2 of a point given as a function of the coordinates (the chain rule with their rates)."""
    pairs = list(zip(coordinates, velocities, strict=True))
    rates = [sum((sp.diff(c, q) * v for q, v in pairs), sp.Integer(0)) for c in position]
    return sp.expand(sum((r**2 for r in rates), sp.Integer(0)))
