"""How a walk ends: the reasons of :meth:`World.run` and the checks of every recorded pose
(divergence, thrown off, fallen through, left the map, reached a hole, flipped over)."""

from __future__ import annotations

import math

import numpy as np
import pybullet

from .. import frames
from ..terrain import REACHED_HOLE

# Reasons of World.run. The first four mean the simulation itself went wrong (a solver
# blow-up, a penetration the contact solver threw out): worth a retry from a nearby spawn.
NON_FINITE = "non-finite pose (simulation diverged)"
THROWN_OFF = "thrown off (speed above 10 m/s)"
FELL_THROUGH = "fell through the terrain"
PYBULLET_ERROR = "pybullet error"
FLIPPED = "flipped over"
LEFT_MAP = "left the map"
# a DEM's hole (terrain.fill_holes: a pit in the heightfield) ends the run as the map's edge
# does, with status ok (the poses before it are real): terrain.REACHED_HOLE, within
# terrain.HOLE_REACH of a hole pixel
RETRIED_REASONS = (NON_FINITE, THROWN_OFF, FELL_THROUGH, PYBULLET_ERROR)


class Checks:
    """The World's checks of a walk (a mixin: it reads the World's ``heights``,
    ``resolution``, ``near_hole`` and ``physics``)."""

    def _limits(self) -> tuple[float, float, float]:
        """(lowest z, half extents x and y) past which a walk has fallen through or left the map."""
        lowest = float(self.heights.min()) - 0.5
        # half extent of the map, less a body width: past it the robot walks off the terrain
        inside_x = self.heights.shape[1] * self.resolution / 2 - 0.1
        inside_y = self.heights.shape[0] * self.resolution / 2 - 0.1
        return lowest, inside_x, inside_y

    def _verdict(self, position, orientation, previous, flipped_for: int, limits) -> tuple[str, str, int]:
        """The checks of one recorded pose: (status, reason, recorded poses flipped in a
        row so far); the reason is empty while the walk goes on. Leaving the map is a normal
        end (status ok): parsing cuts runs at the border anyway."""
        lowest, inside_x, inside_y = limits
        rate = self.physics.rate
        if not (np.all(np.isfinite(position)) and np.all(np.isfinite(orientation))):
            return "failed", NON_FINITE, flipped_for
        if previous is not None and math.dist(position, previous) * rate > 10.0:
            return "failed", THROWN_OFF, flipped_for
        if abs(position[0]) > inside_x or abs(position[1]) > inside_y:
            return "ok", LEFT_MAP, flipped_for
        if self.near_hole is not None and self._over(self.near_hole, position):
            return "ok", REACHED_HOLE, flipped_for
        if position[2] < lowest:
            return "failed", FELL_THROUGH, flipped_for
        roll, pitch, _ = pybullet.getEulerFromQuaternion(orientation)
        flipped_for = flipped_for + 1 if max(abs(roll), abs(pitch)) > 2.0 else 0
        if flipped_for > rate:
            return "failed", FLIPPED, flipped_for
        return "ok", "", flipped_for

    def _over(self, mask: np.ndarray, position) -> bool:
        """True when the pixel under world point ``position`` (x, y, ...) is set in ``mask``."""
        row, col = frames.world_to_pixel(position[0], position[1], mask.shape, self.resolution)
        row = min(max(int(round(float(row))), 0), mask.shape[0] - 1)
        col = min(max(int(round(float(col))), 0), mask.shape[1] - 1)
        return bool(mask[row, col])
