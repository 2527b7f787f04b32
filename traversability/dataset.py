"""Labels, splits and the patch dataset.

Label: traversable (1) when the advancement in dt exceeds the threshold (metres), else 0.
Splits: ``train`` and ``val`` come from maps whose role is ``train``, validation being whole
runs (never a run split between sets), and ``val`` also holds every run of the maps whose role
is ``validation`` (terrain kept for model selection only: real DEMs beside the generated
recipes, so that selection ranks models as the terrain where they are used does); ``test`` and
``evaluation`` are the maps of those roles. Only ``train`` is trained on.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
import pandas as pd

from .config import spawn_round
from .errors import InputError

SPLITS = ("train", "val", "test", "evaluation")
TABLE_COLUMNS = ["map", "texture", "spawn", "run", "t", "advancement", "label", "patch_file", "patch_index"]


def label(advancement, threshold: float) -> np.ndarray:
    """1 where the advancement (metres) is above ``threshold`` metres, else 0 (NaN -> error)."""
    advancement = np.asarray(advancement, dtype=float)
    if np.isnan(advancement).any():
        raise ValueError("advancement holds NaN; parse drops poses without a full time window")
    return (advancement > threshold).astype(np.int8)


def label_table(
    parsed: pd.DataFrame, threshold: float, map_name: str, texture: str, spawn: str, patch_file: str
) -> pd.DataFrame:
    """One row per parsed pose (in the order of the patch array) with its label."""
    return pd.DataFrame(
        {
            "map": map_name,
            "texture": texture,
            "spawn": spawn,
            "run": parsed["run"].to_numpy(np.int32),
            "t": parsed["t"].to_numpy(),
            "advancement": parsed["advancement"].to_numpy(),
            "label": label(parsed["advancement"], threshold),
            "patch_file": patch_file,
            "patch_index": np.arange(len(parsed), dtype=np.int64),
        }
    )[TABLE_COLUMNS]


def run_draws(run_keys: pd.DataFrame, seed: int) -> np.ndarray:
    """A number in [0, 1) per run (rows of ``map``, ``texture``, ``spawn``, ``run``), a hash of the
    run's key and ``seed``: a run's draw depends on that run alone, so that adding a map, or
    runs to a map, leaves every other run in its split. (A permutation of all runs, as before,
    moved a tenth of every map's runs between train and val whenever a map was added.)
    blake2b rather than Python's ``hash``, which is salted per process."""
    keys = zip(run_keys["map"], run_keys["texture"], run_keys["spawn"], run_keys["run"])
    digests = (hashlib.blake2b(f"{seed}/{m}/{t}/{s}/{int(r)}".encode(), digest_size=8).digest() for m, t, s, r in keys)
    return np.fromiter((int.from_bytes(d, "little") / 2.0**64 for d in digests), dtype=float, count=len(run_keys))


def split_runs(
    tables: list[pd.DataFrame], roles: dict[str, str], val_fraction: float, seed: int
) -> dict[str, pd.DataFrame]:
    """Merge labelled tables into the splits. ``roles`` maps each map name to train, validation,
    test or evaluation. Validation holds each run of the train maps (of the config's spawns)
    whose :func:`run_draws` is under ``val_fraction`` (at least one run, and one left to
    train), after which come every row of the validation maps; the rows of active rounds (:func:`traversability.config.spawn_round` > 0:
    poses picked for being hard) go to training only, so validation is the same with or
    without them."""
    empty = pd.DataFrame(
        {
            c: pd.Series(dtype=t)
            for c, t in zip(
                TABLE_COLUMNS, ["object", "object", "object", "int32", "float64", "float64", "int8", "object", "int64"]
            )
        }
    )
    data = pd.concat([t for t in tables if len(t)], ignore_index=True) if any(len(t) for t in tables) else empty
    unknown = set(data["map"]) - set(roles)
    if unknown:
        raise InputError(f"labels of maps without a role in config: {sorted(unknown)}")
    role = data["map"].map(roles)
    empty_validation = sorted(m for m, r in roles.items() if r == "validation" and not (data["map"] == m).any())
    if empty_validation:  # selection ranks models by these maps: without a pose it has nothing
        raise InputError(
            f"maps of role validation without a labelled pose: {', '.join(empty_validation)} (every run ended "
            "before a whole dt window on the map; give them more runs or a longer max_time)"
        )
    splits = {name: data[role == name].reset_index(drop=True) for name in ("test", "evaluation")}
    train = data[role == "train"]
    run_keys = (
        train[["map", "texture", "spawn", "run"]].drop_duplicates().sort_values(["map", "texture", "spawn", "run"])
    )
    run_keys = run_keys[run_keys["spawn"].map(spawn_round).to_numpy() == 0]
    draw = run_draws(run_keys, seed)
    is_chosen = draw < val_fraction
    if len(run_keys) > 1 and not is_chosen.any():  # at least one validation run
        is_chosen[np.argmin(draw)] = True
    if len(run_keys) > 1 and is_chosen.all():  # and at least one training run
        is_chosen[np.argmax(draw)] = False
    chosen = run_keys[is_chosen]
    key = ["map", "texture", "spawn", "run"]
    is_val = train.merge(chosen.assign(_val=True), on=key, how="left")["_val"].fillna(False).to_numpy(bool)
    splits["train"] = train[~is_val].reset_index(drop=True)
    validation = data[role == "validation"]
    splits["val"] = pd.concat([train[is_val], validation], ignore_index=True) if len(validation) else train[is_val]
    splits["val"] = splits["val"].reset_index(drop=True)
    return {name: splits[name] for name in SPLITS}


class _PatchFile:
    """One (N, size, size) ``.npy`` patch array read row by row with ``os.preadv``.

    Not a memory map: the pages of a memory-mapped file that a training touches count in its
    resident memory, which then grows with the dataset (the whole array after an epoch), while
    positional reads leave the data in the kernel's page cache only and copy out one batch."""

    def __init__(self, path: Path):
        try:
            with open(path, "rb") as handle:
                version = np.lib.format.read_magic(handle)
                read_header = (
                    np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
                )
                shape, fortran, dtype = read_header(handle)
                offset = handle.tell()
        except (OSError, ValueError) as error:
            raise InputError(f"{path}: cannot read patches ({error})") from None
        if len(shape) != 3 or fortran or dtype.hasobject:
            raise InputError(f"{path}: not a C-ordered (N, size, size) patch array (shape {shape}, dtype {dtype})")
        self.path, self.shape, self.dtype, self.offset = path, shape, dtype, offset
        self.row_bytes = int(np.prod(shape[1:])) * dtype.itemsize
        if path.stat().st_size < offset + shape[0] * self.row_bytes:
            raise InputError(f"{path}: truncated patch array ({path.stat().st_size} bytes for {shape[0]} patches)")
        self.fd = os.open(path, os.O_RDONLY)

    def read(self, indices: np.ndarray) -> np.ndarray:
        """Rows ``indices`` (sorted for sequential reads) as an array of the file's dtype."""
        out = np.empty((len(indices), *self.shape[1:]), dtype=self.dtype)
        if len(indices) and (indices.min() < 0 or indices.max() >= self.shape[0]):
            raise InputError(f"{self.path}: patch index out of range 0..{self.shape[0] - 1}")
        for k, index in enumerate(indices.tolist()):
            if os.preadv(self.fd, [out[k]], self.offset + index * self.row_bytes) != self.row_bytes:
                raise InputError(f"{self.path}: short read at patch {index}")
        return out

    def close(self) -> None:
        os.close(self.fd)


class PatchStore:
    """Reads patches by (file, index) from ``.npy`` arrays with positional reads, so memory
    does not grow with the dataset; gathering a batch sorts indices per file for sequential
    reads. Files are opened on first use and stay open until :meth:`close`.

    ``files``: the patch files a rule declares as inputs; a table's ``patch_file`` outside them
    is an InputError (a file Snakemake cannot see would break reruns, ``temp()`` and remote
    storage). None (library use: benchmarks, notebooks) opens any file. ``patch_file`` values
    and ``files`` are paths relative to ``root``."""

    def __init__(self, files=None, *, root: str | Path = "."):
        if isinstance(files, (str, os.PathLike)):
            # a lone path would read as a list of characters; the root is a keyword
            raise TypeError(
                f"PatchStore(files) takes a list of patch files, got the path {files!r} (root= for a folder)"
            )
        self.root = Path(root)
        self.declared = None if files is None else {os.path.normpath(str(f)) for f in files}
        self._files: dict[str, _PatchFile] = {}

    def file(self, patch_file: str) -> _PatchFile:
        if patch_file not in self._files:
            if self.declared is not None and os.path.normpath(str(patch_file)) not in self.declared:
                raise InputError(
                    f"{patch_file}: a table points to this patch file, which is not among the "
                    f"rule's inputs ({len(self.declared)} declared patch files)"
                )
            self._files[patch_file] = _PatchFile(self.root / patch_file)
        return self._files[patch_file]

    def gather(self, files: np.ndarray, indices: np.ndarray) -> np.ndarray:
        """Patches (N, size, size) float32 for parallel arrays of files and indices."""
        files, indices = np.asarray(files), np.asarray(indices, dtype=np.int64)
        first = self.file(files[0])
        out = np.empty((len(files), *first.shape[1:]), dtype=np.float32)
        for patch_file in np.unique(files):
            where = np.flatnonzero(files == patch_file)
            order = np.argsort(indices[where], kind="stable")
            out[where[order]] = self.file(patch_file).read(indices[where][order])
        return out

    def close(self) -> None:
        for handle in self._files.values():
            handle.close()
        self._files.clear()

    def __del__(self):
        try:
            self.close()
        except Exception:  # interpreter shutdown: os may be gone already
            pass


def batches(
    table: pd.DataFrame, store: PatchStore, batch_size: int, shuffle: bool, seed: int = 0, limit: int | None = None
):
    """Yield (patches float32 (B, size, size), labels int64 (B,), advancement (B,), row indices)."""
    order = np.random.default_rng(seed).permutation(len(table)) if shuffle else np.arange(len(table))
    if limit is not None:
        order = order[:limit]
    files = table["patch_file"].to_numpy()
    indices = table["patch_index"].to_numpy()
    labels = table["label"].to_numpy(np.int64)
    adv = table["advancement"].to_numpy(np.float32)
    for start in range(0, len(order), batch_size):
        rows = order[start : start + batch_size]
        yield store.gather(files[rows], indices[rows]), labels[rows], adv[rows], rows


def summarize_splits(splits: dict[str, pd.DataFrame]) -> dict:
    """Size, runs and traversable share of each split (for the report)."""
    summary = {}
    for name, table in splits.items():
        runs = table[["map", "texture", "spawn", "run"]].drop_duplicates()
        summary[name] = {
            "patches": int(len(table)),
            "runs": int(len(runs)),
            "maps": sorted(set(table["map"])),
            "traversable_share": float(table["label"].mean()) if len(table) else None,
        }
    return summary
