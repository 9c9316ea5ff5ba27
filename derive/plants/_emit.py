"""Write ``generated/plants/<name>.py`` for every plant of :data:`derive.plants.PLANTS`, and their registry.

Each module holds the plant's description (its names, parameter table, equilibria, angles) and three
Functions emitted as :mod:`derive.emit` emits the cart-pole's: ``mass_matrix(state, params) -> D``,
``forcing(state, u, params) -> forcing`` (``D qddot = forcing``) and ``energy(state, params) -> E``.
"""

from __future__ import annotations

import importlib.util
import os
import pprint
from pathlib import Path

import sympy as sp

from derive.emit import Spec, _emit_spec, header
from derive.plants import PLANTS
from derive.plants._derive import energy, forcing, mass_matrix
from derive.plants._spec import PlantSpec

_PACK = '''

def _pack(value):
    """A nested list of scalars (vector or matrix rows) as one SX matrix."""
    if value and isinstance(value[0], list):
        return ca.blockcat(value)
    return ca.vertcat(*value)
'''


def _inputs(spec: PlantSpec, *names: str):
    docs = {
        "state": (spec.state, "[" + ", ".join(s.name for s in spec.state) + "]"),
        "u": ((spec.input,), f"[{spec.input.name}], {spec.input_meaning} ({spec.input_unit})"),
        "params": (spec.parameter_symbols, "[" + ", ".join(s.name for s in spec.parameter_symbols) + "]"),
    }
    return tuple((name, *docs[name]) for name in names)


def function_specs(spec: PlantSpec) -> list[Spec]:
    """The Functions of a plant's module, in file order."""
    return [
        Spec(
            "mass_matrix",
            "The mass matrix D(q) of D qddot = forcing.",
            _inputs(spec, "state", "params"),
            (("D", mass_matrix(spec)),),
        ),
        Spec(
            "forcing",
            "The forcing of D qddot = forcing: input, dissipation, gravity and the velocity terms.",
            _inputs(spec, "state", "u", "params"),
            (("forcing", forcing(spec)),),
        ),
        Spec(
            "energy",
            "Total energy T + V (V zero at the upright equilibrium).",
            _inputs(spec, "state", "params"),
            (("E", sp.Matrix([energy(spec)])),),
        ),
    ]


def _equilibria(spec: PlantSpec) -> dict[str, tuple[float, ...]]:
    rest = (0.0,) * len(spec.velocities)
    return {name: tuple(float(c) for c in point) + rest for name, point in spec.equilibria.items()}


def plant_source(spec: PlantSpec) -> str:
    """The text of ``generated/plants/<name>.py``."""
    text = header(f"the {spec.name} plant, from derive/plants/{spec.name}.py")
    text += f'''"""The {spec.name} plant: {spec.summary}.

Emitted from its specification, derive/plants/{spec.name}.py.  The state is STATE_NAMES, the input INPUT_NAME
({spec.input_unit}), the parameters PARAMETERS (name, unit, default, rule, meaning) in the order of ``params``.
The dynamics are ``D(q) qddot = forcing(q, qdot, u)``; the runtime solves it for qddot.
"""

import casadi as ca

'''
    table = tuple((p.symbol.name, p.unit, float(p.default), p.rule, p.meaning) for p in spec.parameters)
    text += f"NAME = {spec.name!r}\n"
    text += f"SUMMARY = {spec.summary!r}\n"
    text += f"STATE_NAMES = {tuple(s.name for s in spec.state)!r}\n"
    text += f"INPUT_NAME = {spec.input.name!r}\n"
    text += f"INPUT_UNIT = {spec.input_unit!r}\n"
    text += f"INPUT_MEANING = {spec.input_meaning!r}\n"
    text += f"ANGLES = {tuple(a.name for a in spec.angles)!r}\n"
    text += f"UPRIGHT = {spec.upright!r}\n"
    text += f"TRACK = {spec.track.name!r}\n"
    text += f"SOURCE = {spec.source!r}\n"
    text += "PARAMETERS = " + pprint.pformat(table, width=110) + "\n"
    text += "EQUILIBRIA = " + pprint.pformat(_equilibria(spec), width=110, sort_dicts=False) + "\n"
    text += _PACK
    for function in function_specs(spec):
        text += _emit_spec(function)
    return text


def registry_source() -> str:
    """The text of ``generated/plants/__init__.py``."""
    text = header("the plant registry")
    text += '''"""The plants derive/ emits, one module each (generated/plants/<name>.py)."""

'''
    text += f"PLANTS = {tuple(PLANTS)!r}\n"
    return text


def sources() -> dict[str, str]:
    """Relative path -> text of every file of ``generated/plants/``."""
    files = {"plants/__init__.py": registry_source()}
    for name, spec in PLANTS.items():
        files[f"plants/{name}.py"] = plant_source(spec)
    return files


def load_spec(path: Path) -> PlantSpec:
    """The ``SPEC`` of a specification file (a module written with derive.plants' public API)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"no such file: {path}")
    module_spec = importlib.util.spec_from_file_location(f"_user_plant_{path.stem}", path)
    module = importlib.util.module_from_spec(module_spec)
    module_spec.loader.exec_module(module)
    spec = getattr(module, "SPEC", None)
    if not isinstance(spec, PlantSpec):
        raise TypeError(f"{path} must define SPEC, a derive.plants.PlantSpec; it defines {type(spec).__name__}")
    return spec


def write_spec(path: Path, out_dir: Path) -> Path:
    """Emit the module of the plant specified in ``path`` as ``out_dir/<name>.py`` (atomically)."""
    spec = load_spec(path)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{spec.name}.py"
    partial = target.with_name(f".{target.name}.partial")
    partial.write_text(plant_source(spec))
    os.replace(partial, target)
    return target
