"""Plants as specifications, at run time: :func:`plant`, :func:`plants`, :func:`plant_of` and :func:`plant_dynamics`.

Each plant comes from the module derive/ emitted from its specification (``generated/plants/<name>.py``,
from ``derive/plants/<name>.py``): its state, input, parameters (units, defaults, rules), equilibria and
dynamics ``D(q) qddot = forcing(q, qdot, u)``.  The cart-pole's parameters are :class:`pendulum.Params`,
the paper pipeline's own.

Examples
--------
>>> import pendulum
>>> furuta = pendulum.plant("furuta")
>>> furuta.state_names, furuta.input_name, list(furuta.equilibria)
(('phi', 'theta', 'phidot', 'thetadot'), 'tau', ['up', 'down'])
>>> [name for name in pendulum.plants()]
['cartpole', 'double_cartpole', 'furuta']
"""

from __future__ import annotations

import numpy as np

from pendulum.errors import InputError, InputTypeError
from pendulum.generated.plants import PLANTS as _NAMES
from pendulum.model._params import Params as _CartPoleParams
from pendulum.model._plant import Plant, load_generated_plant

__all__ = ["load_plant", "plant", "plant_dynamics", "plant_of", "plants"]

_LOADED: dict[str, Plant] = {}


def plant(name: str) -> Plant:
    """The plant of that name (see :func:`plants`).

    Parameters
    ----------
    name : str
        ``"cartpole"``, ``"furuta"`` or ``"double_cartpole"``.

    Returns
    -------
    Plant

    Raises
    ------
    InputError
        For an unknown name; the message lists the plants.

    Examples
    --------
    >>> import pendulum
    >>> furuta = pendulum.plant("furuta")
    >>> furuta.input_name, furuta.input_unit, furuta.Params().L_r
    ('tau', 'N m', 0.085)
    """
    if isinstance(name, str) and name in _LOADED:
        return _LOADED[name]
    if not isinstance(name, str) or name not in _NAMES:
        raise InputError(f"unknown plant {name!r}; the plants are {', '.join(map(repr, _NAMES))}")
    if name not in _LOADED:
        _LOADED[name] = load_generated_plant(name, _CartPoleParams if name == "cartpole" else None)
    return _LOADED[name]


def load_plant(path) -> Plant:
    """A plant of your own: the module ``python -m derive --spec my_plant.py --out DIR`` emitted.

    Parameters
    ----------
    path : str or os.PathLike
        ``DIR/<name>.py``.

    Returns
    -------
    Plant
        Also ``pendulum.plant(name)`` from then on, in this process.

    Raises
    ------
    InputError
        If the file does not exist, is not such a module, or names a plant that exists already.

    Examples
    --------
    With a specification file ``my_plant.py`` (see :mod:`derive.plants`; tests/test_plants.py has one),
    ``python -m derive --spec my_plant.py --out plants/``, then ``pendulum.load_plant("plants/my_plant.py")``.
    A path that holds no such module says so:

    >>> import pendulum
    >>> pendulum.load_plant("no/such/plant.py")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    pendulum.errors.InputError: load_plant: no such file 'no/such/plant.py' (emit it with python -m derive ...)
    """
    import importlib.util
    from pathlib import Path

    path = Path(path)
    if not path.is_file():
        raise InputError(f"load_plant: no such file {str(path)!r} (emit it with python -m derive --spec ... --out DIR)")
    spec = importlib.util.spec_from_file_location(f"pendulum_user_plant_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
        loaded = Plant(module)
    except (AttributeError, SyntaxError, TypeError, ValueError) as error:
        raise InputError(f"load_plant: {str(path)!r} is not a plant module emitted by derive --spec: {error}") from None
    if loaded.name in _NAMES or (loaded.name in _LOADED and _LOADED[loaded.name]._module.__file__ != str(path)):
        raise InputError(f"load_plant: a plant named {loaded.name!r} exists already; give yours another name")
    _LOADED[loaded.name] = loaded
    return loaded


def plants() -> dict[str, Plant]:
    """Every plant, by name.

    Returns
    -------
    dict of str to Plant

    Examples
    --------
    >>> import pendulum
    >>> {name: plant.n_states for name, plant in pendulum.plants().items()}
    {'cartpole': 4, 'double_cartpole': 6, 'furuta': 4}
    """
    return {name: plant(name) for name in _NAMES}


def plant_of(params) -> Plant:
    """The plant whose parameters ``params`` are; a TypeError if they are no plant's."""
    owner = getattr(type(params), "plant", None)
    if isinstance(owner, Plant) and isinstance(params, owner.Params):
        return owner
    if isinstance(params, _CartPoleParams):
        return plant("cartpole")
    raise InputTypeError(
        f"params must be a pendulum.Params or another plant's (pendulum.plant(name).Params()), "
        f"got {type(params).__name__}"
    )


def plant_dynamics(state, u: float = 0.0, *, params) -> np.ndarray:
    """The open-loop state derivative of the plant that ``params`` belong to (what :func:`pendulum.dynamics` does
    with another plant's parameters).

    Parameters
    ----------
    state : array_like, shape (n,)
        The plant's state (``pendulum.plant(name).state_names``).
    u : float
        The input (a force in N or a torque in N m: ``pendulum.plant(name).input_unit``).
    params : Params
        The plant's parameters, e.g. ``pendulum.plant("furuta").Params()``; they say which plant.

    Returns
    -------
    numpy.ndarray, shape (n,)

    Raises
    ------
    InputError
        If the state has the wrong length for the plant (the message names both) or is not finite.

    Examples
    --------
    >>> import pendulum
    >>> furuta = pendulum.plant("furuta")
    >>> plant_dynamics(furuta.equilibria["up"], 0.0, params=furuta.Params()).tolist()
    [0.0, 0.0, 0.0, 0.0]
    """
    owner = plant_of(params)
    state = owner.check_state(state)
    try:
        force = float(u)
    except (TypeError, ValueError):
        raise InputError(f"u must be a real number ({owner.input_name}, {owner.input_unit}), got {u!r}") from None
    return np.array(owner.dynamics_function(state, force, params.vector()).full()).ravel()
