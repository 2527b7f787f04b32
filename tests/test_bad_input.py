"""Bad files fail with one clear message naming the file, and leave no partial output."""

import numpy as np
import pandas as pd
import pytest
import torch

from traversability.errors import InputError
from traversability.inference import load_checkpoint, save_checkpoint
from traversability.io import load_heightmap, read_parquet, save_heightmap, write_parquet
from traversability.models import build_model
from traversability.trajectory import parse_trajectories

META = {
    "architecture": "microresnet-7x7-se",
    "task": "classification",
    "patch": {"behind": 0.71, "ahead": 0.84, "resolution": 0.02, "size": 78, "threshold": 0.2},
}


def test_corrupt_parquet_names_the_file(tmp_path):
    path = tmp_path / "runs.parquet"
    path.write_bytes(b"PAR1 this is not a parquet file")
    with pytest.raises(InputError, match=f"{path}: not a readable parquet file"):
        read_parquet(path)


def test_empty_trajectory_names_the_file():
    empty = pd.DataFrame({c: [] for c in ["run", "t", "x", "y", "z", "qx", "qy", "qz", "qw"]})
    with pytest.raises(InputError, match="runs/a-none-random.parquet: empty trajectory"):
        parse_trajectories(
            empty, pd.DataFrame({"run": [], "status": []}), (100, 100), 0.02, 2.0, source="runs/a-none-random.parquet"
        )


def test_checkpoint_of_another_architecture_names_the_file(tmp_path):
    path = tmp_path / "model.pt"
    save_checkpoint(path, build_model("microresnet-3x3"), META)  # weights of another architecture
    with pytest.raises(InputError, match=f"{path}: not a checkpoint of this tool or of another architecture"):
        load_checkpoint(path)


def test_checkpoints_never_run_code(tmp_path):
    class Evil:
        def __reduce__(self):
            return (print, ("pwned",))

    path = tmp_path / "evil.pt"
    torch.save({"state_dict": {}, "meta": Evil()}, path)
    with pytest.raises(InputError, match="not a readable model file"):
        load_checkpoint(path)


def test_heightmap_archive_errors_name_the_file(tmp_path):
    with pytest.raises(InputError, match="heightmap file not found"):
        load_heightmap(tmp_path / "none.npz")
    bad = tmp_path / "bad.npz"
    np.savez(bad, something=np.zeros(3))
    with pytest.raises(InputError, match=f"{bad}: not a heightmap archive"):
        load_heightmap(bad)
    nan = tmp_path / "nan.npz"
    save_heightmap(nan, np.full((10, 10), np.nan, np.float32), 0.02)
    with pytest.raises(InputError, match=f"{nan}: heightmap holds 100 NaN"):
        load_heightmap(nan)


def test_an_interrupted_write_leaves_nothing_under_the_final_name(tmp_path, monkeypatch):
    path = tmp_path / "table.parquet"

    def explode(self, *args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(pd.DataFrame, "to_parquet", explode)
    with pytest.raises(KeyboardInterrupt):
        write_parquet(pd.DataFrame({"a": [1]}), path)
    assert list(tmp_path.iterdir()) == []
