"""The particle kinds by name (``sphjet.Kind``): the byte values of ``Simulation.kind``, of
the frames' ``kind`` field and of checkpoints (the engine's ``particles::Kind``)."""

from __future__ import annotations

import enum


class Kind(enum.IntEnum):
    """What a particle is: the values of ``Simulation.kind``, of frames and of checkpoints."""

    FLUID = 0
    WALL = 1
    #: A nozzle buffer particle: moving at the jet speed, it becomes fluid at the exit plane.
    INLET = 2
