"""Patch geometry and oriented crops: the one place that cuts a patch from a map.

A patch is square, ``size`` x ``size`` px at the map's resolution. The robot's heading points
to +column (rightwards), the pose sensor sits ``behind`` metres from the left edge (the
footprint behind the sensor), the ground ``ahead`` metres in front fills the rest (the head
plus the flat-ground advancement in dt), centred across. Row 0 of a patch is the robot's
left. Heights are metres relative to the terrain under the pose sensor.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import cv2
import numpy as np

from . import frames
from .errors import InputError
from .io import load_heightmap, read_parquet, write_npy

cv2.setNumThreads(0)  # one patch at a time is faster single-threaded; jobs parallelise instead


@dataclass(frozen=True)
class PatchGeometry:
    behind: float  # metres of ground behind the pose sensor (robot footprint)
    ahead: float  # metres of ground ahead of the pose sensor
    resolution: float  # metres per pixel

    @property
    def size(self) -> int:
        # half-up rounding with a tolerance: (0.71 + 0.84) / 0.02 is 77.4999... in floats
        return int(math.floor((self.behind + self.ahead) / self.resolution + 0.5 + 1e-6))

    @property
    def sensor_col(self) -> float:
        """Fractional column of the pose sensor in the patch."""
        return self.behind / self.resolution - 0.5

    @property
    def sensor_row(self) -> float:
        return self.size / 2 - 0.5

    def to_dict(self) -> dict:
        return {**asdict(self), "size": self.size}

    @classmethod
    def from_dict(cls, patch: dict) -> PatchGeometry:
        """The geometry of a ``to_dict`` record: a calibration's or a checkpoint's ``patch``
        (extra keys such as ``size`` or ``threshold`` are ignored)."""
        return cls(float(patch["behind"]), float(patch["ahead"]), float(patch["resolution"]))


def patch_geometry(
    footprint_behind: float, sensor_to_head: float, advancement: float, resolution: float, shift: float = 0.0
) -> PatchGeometry:
    """Geometry after the thesis: footprint behind, head offset plus the flat-ground
    advancement in dt ahead (0.71 m + 0.14 m + 0.70 m -> 78 px at 2 cm/px for Krock).
    ``shift`` (m) moves the patch that far forward, its size kept: ``shift`` less of the
    footprint behind the sensor, as much more ground ahead (``calibration.patch_shift``).
    It must leave the sensor inside the patch: a ValueError otherwise."""
    behind, ahead = footprint_behind - shift, sensor_to_head + advancement + shift
    if behind <= 0 or ahead <= 0:
        raise ValueError(
            f"a patch shifted {shift:g} m forward leaves the pose sensor outside it "
            f"({behind:.3f} m behind, {ahead:.3f} m ahead): the shift must lie between "
            f"{-(sensor_to_head + advancement):.3f} and {footprint_behind:.3f} m"
        )
    return PatchGeometry(behind=behind, ahead=ahead, resolution=resolution)


def patch_to_world(geometry: PatchGeometry, x: float, y: float, yaw: float):
    """2x3 affine matrix taking patch (col, row) to world metres, for outlining patches."""
    res = geometry.resolution
    c, s = math.cos(yaw), math.sin(yaw)
    # patch pixel (j, i): forward u = (j + 0.5) res - behind, left v = (size/2 - i - 0.5) res
    u0, v0 = 0.5 * res - geometry.behind, (geometry.size / 2 - 0.5) * res
    return np.array([[c * res, s * res, x + c * u0 - s * v0], [s * res, -c * res, y + s * u0 + c * v0]])


class Cropper:
    """Crops oriented patches from one heightmap.

    The map is padded once by edge replication, so patches that reach past the map edge
    continue its border heights; each crop is a ``cv2.warpAffine`` of a small window around
    the robot (its cost grows with the source size, a window keeps it ~4x cheaper).
    """

    def __init__(self, heights: np.ndarray, resolution: float, geometry: PatchGeometry, source: str = "heightmap"):
        if abs(resolution - geometry.resolution) > 1e-9:
            raise InputError(
                f"{source}: resolution {resolution} m/px differs from the patch resolution {geometry.resolution} m/px"
            )
        if min(np.shape(heights)) < geometry.size:
            raise InputError(
                f"{source}: heightmap of {np.shape(heights)[0]}x{np.shape(heights)[1]} px is smaller "
                f"than one patch ({geometry.size} px)"
            )
        self.heights = np.asarray(heights, dtype=np.float32)
        self.geometry = geometry
        size = geometry.size
        reach = math.hypot(max(geometry.behind, geometry.ahead) / resolution, size / 2)
        self.half = int(math.ceil(reach)) + 2
        self.padded = cv2.copyMakeBorder(self.heights, self.half, self.half, self.half, self.half, cv2.BORDER_REPLICATE)

    def crop(self, row: float, col: float, yaw: float, relative: bool = True) -> np.ndarray:
        """One patch (size, size), float32; heights relative to the ground under the pose, or
        absolute with ``relative=False``."""
        return self.crop_many([row], [col], [yaw], dtype=np.float32, relative=relative)[0]

    def crop_many(self, rows, cols, yaws, dtype=np.float16, chunk: int = 512, relative: bool = True) -> np.ndarray:
        """Patches (N, size, size) relative to the ground under each pose (absolute heights
        with ``relative=False``).

        The per-patch work is cut to one ``cv2.warpAffine``
        call: the affine matrices, window corners and ground heights of all poses are
        computed at once, each warp writes straight into a float32 buffer of ``chunk``
        patches (no temporary per patch), and the ground is subtracted and the result cast
        to ``dtype`` a chunk at a time (a chunk stays in cache)."""
        g, half, size = self.geometry, self.half, self.geometry.size
        rows, cols, yaws = (np.asarray(v, dtype=float).reshape(-1) for v in (rows, cols, yaws))
        n = len(rows)
        out = np.empty((n, size, size), dtype=dtype)
        if n == 0:
            return out
        c, s = np.cos(yaws), np.sin(yaws)
        r0, c0 = np.floor(rows).astype(np.intp), np.floor(cols).astype(np.intp)
        rp, cp = rows - r0 + half, cols - c0 + half  # robot in window pixels
        b = g.behind / g.resolution
        matrices = np.empty((n, 2, 3))
        matrices[:, 0, 0], matrices[:, 0, 1] = c, s
        matrices[:, 0, 2] = cp + c * (0.5 - b) - s * (size / 2 - 0.5)
        matrices[:, 1, 0], matrices[:, 1, 1] = -s, c
        matrices[:, 1, 2] = rp - s * (0.5 - b) - c * (size / 2 - 0.5)
        if relative:
            ground = frames.bilinear(self.heights, rows, cols).astype(np.float32)
        buffer = np.empty((min(chunk, n), size, size), dtype=np.float32)
        padded, width, dsize, warp = self.padded, 2 * half + 1, (size, size), cv2.warpAffine
        flags, border = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, cv2.BORDER_REPLICATE
        corners = list(zip(r0.tolist(), c0.tolist()))
        for first in range(0, n, chunk):
            count = min(chunk, n - first)
            for k in range(count):
                i, j = corners[first + k]
                warp(
                    padded[i : i + width, j : j + width],
                    matrices[first + k],
                    dsize,
                    dst=buffer[k],
                    flags=flags,
                    borderMode=border,
                )
            block = buffer[:count]
            if relative:
                np.subtract(block, ground[first : first + count, None, None], out=block)
            target = out[first : first + count]
            if target.dtype == np.float16:
                # OpenCV's float16 conversion is vectorised (F16C), NumPy's is not: 15x faster
                cv2.add(block.reshape(-1, size), 0.0, dst=target.reshape(-1, size), dtype=cv2.CV_16F)
            else:
                target[...] = block
        return out


def crop_run(heightmap, parsed, geometry: PatchGeometry, out) -> int:
    """Crop the patch of every parsed pose of one run (``parsed``: the parse stage's Parquet
    table, its ``row``, ``col`` and ``yaw``) from the map file ``heightmap`` and write them,
    (N, size, size) float16, to ``out`` atomically; the number of patches."""
    heights, resolution = load_heightmap(heightmap)
    poses = read_parquet(parsed)
    patches = Cropper(heights, resolution, geometry, source=str(heightmap)).crop_many(
        poses["row"], poses["col"], poses["yaw"]
    )
    write_npy(patches, out)
    return len(patches)


def hole_touched(cropper_of_holes: Cropper, rows, cols, yaws, chunk: int = 1024) -> np.ndarray:
    """True for each pose whose patch reads a hole: its crop of the hole mask (1 on holes) by
    the same bilinear warp as the heights' is non-zero somewhere (warpAffine's weights are
    tabulated in 1/32 px, so a pixel the warp does not read weighs exactly 0)."""
    touched = np.zeros(len(rows), dtype=bool)
    for first in range(0, len(rows), chunk):
        part = slice(first, first + chunk)
        patches = cropper_of_holes.crop_many(rows[part], cols[part], yaws[part], dtype=np.float32, relative=False)
        touched[part] = patches.reshape(len(patches), -1).max(axis=1) > 0
    return touched
