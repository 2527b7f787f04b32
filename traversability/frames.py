"""The world and heightmap frames: the one place that converts between them.

World frame: origin at the map centre, x east, y north, z up, metres.
Heightmap array ``H`` of shape (rows, cols): row 0 is the north edge, column 0 the
west edge; pixel (r, c) has its centre at

    x = (c + 0.5 - cols / 2) * resolution
    y = (rows / 2 - r - 0.5) * resolution

Yaw 0 faces +x (east) and grows counter-clockwise (towards north).
"""

from __future__ import annotations

import numpy as np


def pixel_to_world(row, col, shape: tuple[int, int], resolution: float):
    """Centre of pixel (row, col) (fractional allowed) in world metres, as (x, y)."""
    rows, cols = shape
    x = (np.asarray(col, dtype=float) + 0.5 - cols / 2.0) * resolution
    y = (rows / 2.0 - np.asarray(row, dtype=float) - 0.5) * resolution
    return x, y


def world_to_pixel(x, y, shape: tuple[int, int], resolution: float):
    """Fractional (row, col) of world point (x, y); integer values are pixel centres."""
    rows, cols = shape
    col = np.asarray(x, dtype=float) / resolution + cols / 2.0 - 0.5
    row = rows / 2.0 - 0.5 - np.asarray(y, dtype=float) / resolution
    return row, col


def map_extent(shape: tuple[int, int], resolution: float) -> tuple[float, float, float, float]:
    """(west, east, south, north) edges of the map in world metres, for ``imshow(extent=...)``."""
    rows, cols = shape
    half_w, half_h = cols * resolution / 2.0, rows * resolution / 2.0
    return (-half_w, half_w, -half_h, half_h)


def bilinear(heightmap: np.ndarray, row, col) -> np.ndarray:
    """Heights at fractional pixel coordinates, clamped at the edges."""
    rows, cols = heightmap.shape
    row = np.clip(np.asarray(row, dtype=float), 0, rows - 1)
    col = np.clip(np.asarray(col, dtype=float), 0, cols - 1)
    r0 = np.minimum(np.floor(row).astype(int), rows - 2 if rows > 1 else 0)
    c0 = np.minimum(np.floor(col).astype(int), cols - 2 if cols > 1 else 0)
    fr, fc = row - r0, col - c0
    r1, c1 = np.minimum(r0 + 1, rows - 1), np.minimum(c0 + 1, cols - 1)
    top = heightmap[r0, c0] * (1 - fc) + heightmap[r0, c1] * fc
    bottom = heightmap[r1, c0] * (1 - fc) + heightmap[r1, c1] * fc
    return top * (1 - fr) + bottom * fr


def height_at(heightmap: np.ndarray, resolution: float, x, y) -> np.ndarray:
    """Terrain height (metres) under world point (x, y), bilinearly interpolated."""
    row, col = world_to_pixel(x, y, heightmap.shape, resolution)
    return bilinear(heightmap, row, col)


def quaternion_to_euler(qx, qy, qz, qw):
    """Roll, pitch, yaw (radians, ZYX convention, as pybullet's getEulerFromQuaternion)."""
    qx, qy, qz, qw = (np.asarray(v, dtype=float) for v in (qx, qy, qz, qw))
    roll = np.arctan2(2 * (qw * qx + qy * qz), 1 - 2 * (qx * qx + qy * qy))
    pitch = np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1.0, 1.0))
    yaw = np.arctan2(2 * (qw * qz + qx * qy), 1 - 2 * (qy * qy + qz * qz))
    return roll, pitch, yaw
