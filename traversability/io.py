"""Atomic file output and small readers with clear errors.

Every output is written to a temporary file in the same folder and renamed into place, so an
interrupted job never leaves a half-written file under the final name.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import InputError

_UMASK = os.umask(0)
os.umask(_UMASK)


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path next to ``path``; rename it to ``path`` on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(handle)
    os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600 files; outputs get the usual mode
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_parquet(frame: pd.DataFrame, path) -> None:
    with atomic_path(path) as tmp:
        frame.to_parquet(tmp, index=False)


def read_parquet(path) -> pd.DataFrame:
    try:
        # opened here rather than by pyarrow's C++ reader, so that Python's audit hooks see the
        # read (workflow.run_script's input audit); pyarrow reads the handle to the same frame
        with open(path, "rb") as handle:
            return pd.read_parquet(handle)
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except Exception as error:  # pyarrow raises several types for corrupt files
        raise InputError(f"{path}: not a readable parquet file ({type(error).__name__}: {error})") from None


def write_json(data, path) -> None:
    with atomic_path(path) as tmp, open(tmp, "w") as stream:
        json.dump(data, stream, indent=2, sort_keys=True, default=float)
        stream.write("\n")


def read_json(path):
    try:
        with open(path) as stream:
            return json.load(stream)
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except json.JSONDecodeError as error:
        raise InputError(f"{path}: not valid JSON ({error})") from None


def write_npy(array: np.ndarray, path) -> None:
    with atomic_path(path) as tmp:
        np.save(tmp, array)


def save_heightmap(path, heights: np.ndarray, resolution: float, holes=None, georeference=None) -> None:
    """A map archive: ``heights`` (metres, finite), ``resolution`` (m/px); with ``holes`` (bool,
    the heights' shape, True where the source DEM had no data: filled low, see
    :func:`traversability.terrain.fill_holes`) when any, and the ``georeference`` of the map's grid
    (:class:`traversability.raster.Georeference`) when it has a real one."""
    extras = {}
    if holes is not None and np.any(holes):
        extras["holes"] = np.asarray(holes, dtype=bool)
    if georeference is not None and georeference.georeferenced:
        extras["transform"] = np.asarray(georeference.transform, dtype=np.float64)
        extras["crs"] = np.asarray(georeference.crs or "")
    with atomic_path(path) as tmp:
        np.savez_compressed(tmp, heights=heights.astype(np.float32), resolution=np.float64(resolution), **extras)


def load_heightmap(path) -> tuple[np.ndarray, float]:
    """(heights in metres, resolution in m/px) of a map written by the terrain rule."""
    from .terrain import check_heightmap

    try:
        with np.load(path, allow_pickle=False) as data:
            heights, resolution = data["heights"], float(data["resolution"])
    except FileNotFoundError:
        raise InputError(f"{path}: heightmap file not found") from None
    except (OSError, ValueError, KeyError) as error:
        raise InputError(f"{path}: not a heightmap archive ({error})") from None
    return check_heightmap(heights, str(path)), resolution


def load_heightmaps(paths) -> dict[str, tuple[np.ndarray, float]]:
    """{map name (the file's stem): (heights, resolution)} of the terrain rule's ``paths``."""
    return {Path(path).stem: load_heightmap(path) for path in paths}


def load_holes(path) -> np.ndarray | None:
    """The hole mask (bool, the heights' shape) of a map archive, None when it has no holes."""
    with np.load(path, allow_pickle=False) as data:
        return data["holes"] if "holes" in data else None
