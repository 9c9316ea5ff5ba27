"""Control laws, each a separate specification: a symbolic ``u(state, gains, params)``.

A :class:`ControlLaw` names its gains (with meaning and unit), gives the law
as a SymPy expression in the plant's state and parameters and its own gains,
and, for a smooth law, the named closed-loop equilibria at which derive/
linearises it.  A law is written for one plant: the paper's cart-pole
(derive/model.py) unless it names a specification of derive/plants/, whose
state, parameters and input it then uses (``furuta_unified.py``).
``derive/emit.py`` writes, for every law in :data:`LAWS`:

- ``u_<name>(state, gains, params) -> u``, always;
- for a smooth law with equilibria: the closed-loop Jacobians
  ``A_<name>_<equilibrium>(gains, params)`` and characteristic polynomials
  ``charpoly_<name>_<equilibrium>(gains, params)``, and in
  ``generated/conditions.py`` its Routh-Hurwitz conditions and Descartes
  patterns.

Adding a controller is one module here that defines a ``ControlLaw`` and its
entry in :data:`LAWS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from derive.plants._spec import PlantSpec

NONSMOOTH = (sp.Piecewise, sp.Max, sp.Min, sp.Abs, sp.sign, sp.Heaviside)


@dataclass(frozen=True)
class ControlLaw:
    """One controller: its name, gains and symbolic law.

    Attributes
    ----------
    name : str
        Emitted as ``u_<name>``; a Python identifier.
    summary : str
        One line for the generated docstrings.
    gains : tuple of sympy.Symbol
        The gain vector, in order.
    gain_doc : dict of str to str
        Meaning and unit of each gain.
    law : sympy.Expr
        ``u`` in terms of the plant state, the plant parameters and ``gains``.
    equilibria : dict of str to dict
        Named closed-loop equilibria (state symbol -> value) at which a smooth
        law is linearised; empty for none.
    paper_assumptions : dict
        Extra substitutions of the paper's simplified form (besides the plant's).
    bound_gain, partial_gain : sympy.Symbol or None
        Delta3 > 0 is reduced to a lower bound on ``bound_gain``, written as
        partial fractions in ``partial_gain`` (see derive.stability.delta3_bound_terms).
    plant : PlantSpec or None
        The plant the law is written for: a specification of derive/plants/ (``u`` is then its input, in
        its state and parameters), or None for the paper's cart-pole of derive/model.py (the default).
        ``paper_assumptions`` apply to the paper's cart-pole only: a law on another plant is emitted
        in the general form alone.
    """

    name: str
    summary: str
    gains: tuple[sp.Symbol, ...]
    gain_doc: dict[str, str]
    law: sp.Expr
    equilibria: dict[str, dict] = field(default_factory=dict)
    paper_assumptions: dict = field(default_factory=dict)
    bound_gain: sp.Symbol | None = None
    partial_gain: sp.Symbol | None = None
    plant: PlantSpec | None = None

    def __post_init__(self) -> None:
        if not self.name.isidentifier():
            raise ValueError(f"controller name {self.name!r} is not an identifier")
        if set(self.gain_doc) != {s.name for s in self.gains}:
            raise ValueError(f"{self.name}: gain_doc must document exactly the gains {self.gains}")
        if self.plant is not None and self.paper_assumptions:
            raise ValueError(f"{self.name}: paper_assumptions are the cart-pole's; this law is for {self.plant.name}")

    @property
    def plant_name(self) -> str:
        """The name of the plant the law is written for (``pendulum.plant(name)``)."""
        return "cartpole" if self.plant is None else self.plant.name

    @property
    def smooth(self) -> bool:
        """True when the law has no switching or kink (no Piecewise, Max, Min, Abs, sign)."""
        return not self.law.has(*NONSMOOTH)

    @property
    def analysed(self) -> bool:
        """Whether derive/ emits the closed-loop linearisation (a smooth law with named equilibria)."""
        return self.smooth and bool(self.equilibria)

    def __hash__(self) -> int:  # dict fields: hash by name, which is unique in LAWS
        return hash(self.name)


def _laws() -> tuple[ControlLaw, ...]:
    from derive.controllers import energy_lqr, furuta_unified, unified

    return (unified.UNIFIED, energy_lqr.ENERGY_LQR, furuta_unified.FURUTA_UNIFIED)


#: Every controller emitted into generated/, by name.
LAWS: dict[str, ControlLaw] = {law.name: law for law in _laws()}
