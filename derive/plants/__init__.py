"""Plants as specifications: one module per plant, each with its ``SPEC`` (:class:`PlantSpec`).

Adding a plant is one module here plus its entry in :data:`PLANTS`; ``make derive`` emits
``generated/plants/<name>.py`` from it.  A plant of your own, outside the repository, is a file that defines
``SPEC`` with this public API (:class:`PlantSpec`, :class:`Parameter`, :func:`planar_speed2`):
``python -m derive --spec my_plant.py --out DIR`` emits ``DIR/<name>.py``, and
``pendulum.load_plant("DIR/<name>.py")`` loads it.
"""

from derive.plants import cartpole, double_cartpole, furuta
from derive.plants._spec import Parameter, PlantSpec, planar_speed2

#: Every plant, by name, in the order the generated registry lists them.
PLANTS: dict[str, PlantSpec] = {spec.name: spec for spec in (cartpole.SPEC, furuta.SPEC, double_cartpole.SPEC)}

__all__ = ["PLANTS", "Parameter", "PlantSpec", "planar_speed2"]
