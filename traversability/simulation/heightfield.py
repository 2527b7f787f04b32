"""The terrain of a World: a heightmap laid as pybullet's heightfield, and the pixels near its holes."""

from __future__ import annotations

import numpy as np
import pybullet

from ..terrain import HOLE_REACH


def add_heightfield(call, heights: np.ndarray, resolution: float, friction: float) -> int:
    """Body id of ``heights`` (metres, row 0 north, frames.py) as a static heightfield of
    ``resolution`` m/px and lateral ``friction``, in the client that ``call`` binds."""
    rows, cols = heights.shape
    # pybullet lays array row r at y = (r - (R-1)/2) * res, i.e. row 0 south, and names
    # the axes the other way round from numpy: flip so that row 0 is north (frames.py).
    data = np.flipud(heights).astype(np.float64).ravel()
    shape = call(
        pybullet.createCollisionShape,
        pybullet.GEOM_HEIGHTFIELD,
        meshScale=[resolution, resolution, 1.0],
        heightfieldData=data.tolist(),
        numHeightfieldRows=cols,
        numHeightfieldColumns=rows,
    )
    # pybullet centres the heights on (min + max) / 2; raise the body to undo it
    offset = (float(heights.min()) + float(heights.max())) / 2.0
    body = call(pybullet.createMultiBody, 0, shape, -1, [0, 0, offset], [0, 0, 0, 1])
    call(pybullet.changeDynamics, body, -1, lateralFriction=friction)
    return body


def near_holes(holes: np.ndarray | None, resolution: float) -> np.ndarray | None:
    """Pixels within HOLE_REACH of a hole of ``holes`` (bool), None where the map has none."""
    if holes is None or not np.any(holes):
        return None
    import cv2

    distance = cv2.distanceTransform((~np.asarray(holes, dtype=bool)).astype(np.uint8), cv2.DIST_L2, 5)
    return distance * resolution <= HOLE_REACH
