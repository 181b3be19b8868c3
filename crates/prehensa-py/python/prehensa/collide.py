"""Contact detection queries on a scene or a running simulation."""

from __future__ import annotations

from typing import Union

import numpy as np

from prehensa._native import Scene, Simulation


def contacts(scene_or_sim: Union[Scene, Simulation], margin: float | None = None,
             max_per_pair: int | None = None) -> np.ndarray:
    """The contacts the collision stage finds — rigid shape pairs (primitives and triangle
    meshes), pad nodes against shapes, pads against pads — in a simulation's current state, or
    in a scene as it starts; the same the next step will see (``margin`` in m and
    ``max_per_pair`` override the scene's settings). A structured array with fields ``body_a``,
    ``body_b`` (``'articulation/geometry'``, a fixed shape being ``'world/<name>'``, or
    ``'articulation/pad'``), ``pad`` and ``node`` (side a's pad and its mesh node, -1 for a rigid
    shape), ``point`` (3,), ``normal`` (3,) (from b towards a), ``gap`` (m, negative when
    penetrating) and ``id`` (stable from one step to the next while the contact lasts)."""
    sim = Simulation(scene_or_sim) if isinstance(scene_or_sim, Scene) else scene_or_sim
    return sim.contacts(margin, max_per_pair)
