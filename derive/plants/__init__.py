"""Plants as specifications: one module per plant, each with its ``SPEC`` (:class:`PlantSpec`).

Adding a plant is one module here, ``<name>.py`` with its ``SPEC`` named ``<name>``: :data:`PLANTS` finds
every such module, and ``make derive`` emits ``generated/plants/<name>.py`` from it.  A plant of your own,
outside the repository, is a file that defines ``SPEC`` with this public API (:class:`PlantSpec`,
:class:`Parameter`, :func:`planar_speed2`): ``python -m derive --spec my_plant.py --out DIR`` emits
``DIR/<name>.py``, and ``pendulum.load_plant("DIR/<name>.py")`` loads it.
"""

import importlib
import pkgutil

from derive.plants._spec import Parameter, PlantSpec, planar_speed2


def _discover() -> dict[str, PlantSpec]:
    """The SPEC of every public module of this package: the paper's cart-pole first, then by name."""
    names = sorted((m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_")),
                   key=lambda name: (name != "cartpole", name))  # fmt: skip
    found = {}
    for name in names:
        spec = getattr(importlib.import_module(f"{__name__}.{name}"), "SPEC", None)
        if not isinstance(spec, PlantSpec) or spec.name != name:
            raise TypeError(f"derive/plants/{name}.py must define SPEC, a PlantSpec named {name!r}")
        found[name] = spec
    return found


#: Every plant, by name, in the order the generated registry lists them.
PLANTS: dict[str, PlantSpec] = _discover()

__all__ = ["PLANTS", "Parameter", "PlantSpec", "planar_speed2"]
