import numpy as np
import pandas as pd
import pytest

from traversability.dataset import PatchStore, batches, label, label_table, split_runs
from traversability.errors import InputError


def test_label_is_strictly_above_the_threshold():
    np.testing.assert_array_equal(label([0.1, 0.2, 0.2001, -0.5, 0.7], 0.2), [0, 0, 1, 0, 1])
    with pytest.raises(ValueError):
        label([np.nan], 0.2)


def table(map_name, runs, per_run=20):
    parsed = pd.DataFrame(
        {
            "run": np.repeat(np.arange(runs), per_run),
            "t": np.tile(np.arange(per_run) * 0.02, runs),
            "advancement": np.linspace(-0.1, 0.6, runs * per_run),
        }
    )
    return label_table(parsed, 0.2, map_name, "none", "random", f"results/patches/{map_name}-none-random.npy")


def test_splits_keep_runs_whole_and_test_maps_apart():
    tables = [table("a", 30), table("b", 20), table("q", 5)]
    splits = split_runs(tables, {"a": "train", "b": "train", "q": "test"}, 0.1, seed=3)
    key = ["map", "texture", "spawn", "run"]
    train_runs = set(map(tuple, splits["train"][key].to_numpy()))
    val_runs = set(map(tuple, splits["val"][key].to_numpy()))
    assert train_runs and val_runs and not (train_runs & val_runs)
    assert 1 <= len(val_runs) <= 12  # about 10 % of 50 runs, each drawn on its own
    assert set(splits["test"]["map"]) == {"q"}
    assert "q" not in set(splits["train"]["map"]) | set(splits["val"]["map"])
    assert len(splits["train"]) + len(splits["val"]) == 50 * 20
    again = split_runs(tables, {"a": "train", "b": "train", "q": "test"}, 0.1, seed=3)
    pd.testing.assert_frame_equal(again["val"], splits["val"])


def test_a_validation_map_validates_whole_and_leaves_the_train_maps_split_as_before():
    tables = [table("a", 30), table("b", 20), table("r", 6), table("q", 5)]
    roles = {"a": "train", "b": "train", "r": "validation", "q": "test"}
    splits = split_runs(tables, roles, 0.1, seed=3)
    assert set(splits["val"]["map"]) == {"a", "b", "r"} and (splits["val"]["map"] == "r").sum() == 6 * 20
    assert "r" not in set(splits["train"]["map"]) | set(splits["test"]["map"])
    # the train maps' share of validation is drawn as without the validation map
    without = [t for t in tables if t["map"].iloc[0] != "r"]
    alone = split_runs(without, {m: r for m, r in roles.items() if m != "r"}, 0.1, seed=3)
    pd.testing.assert_frame_equal(splits["train"], alone["train"])
    pd.testing.assert_frame_equal(splits["val"][splits["val"]["map"] != "r"], alone["val"])
    with pytest.raises(InputError, match="maps of role validation without a labelled pose: r "):
        split_runs(without, roles, 0.1, seed=3)


def test_adding_a_map_or_runs_leaves_every_other_run_in_its_split():
    roles = {"a": "train", "b": "train", "c": "train"}
    key = ["map", "texture", "spawn", "run"]

    def val_runs(tables):
        return set(map(tuple, split_runs(tables, roles, 0.2, seed=3)["val"][key].to_numpy()))

    before = val_runs([table("a", 30), table("b", 20)])
    with_map = val_runs([table("a", 30), table("b", 20), table("c", 25)])
    assert {r for r in with_map if r[0] != "c"} == before
    more_runs = val_runs([table("a", 45), table("b", 20)])
    assert {r for r in more_runs if r[0] != "a" or r[3] < 30} == before
    assert 0.1 < len(with_map) / 75 < 0.3  # the share holds over the maps
    # another seed draws other runs
    other = set(map(tuple, split_runs([table("a", 30), table("b", 20)], roles, 0.2, seed=4)["val"][key].to_numpy()))
    assert other != before


def test_a_split_keeps_one_run_each_side_however_few():
    two = split_runs([table("a", 2)], {"a": "train"}, 0.01, seed=0)
    assert two["val"]["run"].nunique() == 1 and two["train"]["run"].nunique() == 1
    most = split_runs([table("a", 2)], {"a": "train"}, 0.99, seed=0)
    assert most["val"]["run"].nunique() == 1 and most["train"]["run"].nunique() == 1


def test_batches_gather_the_right_patches(tmp_path):
    patches = np.arange(10 * 4 * 4, dtype=np.float16).reshape(10, 4, 4)
    np.save(tmp_path / "p.npy", patches)
    frame = pd.DataFrame(
        {"patch_file": "p.npy", "patch_index": [7, 2, 5], "label": [1, 0, 1], "advancement": [0.3, 0.1, 0.4]}
    )
    got = list(batches(frame, PatchStore(root=tmp_path), batch_size=2, shuffle=False))
    np.testing.assert_array_equal(got[0][0][0], patches[7])
    np.testing.assert_array_equal(got[0][0][1], patches[2])
    np.testing.assert_array_equal(got[1][0][0], patches[5])
    assert got[0][1].tolist() == [1, 0]


def test_reading_a_whole_patch_file_leaves_resident_memory_flat(tmp_path):
    # 60,000 patches of 32 x 32 float16: 123 MB, more than the allowed growth
    import psutil

    patches = np.lib.format.open_memmap(tmp_path / "p.npy", mode="w+", dtype=np.float16, shape=(60000, 32, 32))
    patches[:] = np.arange(60000, dtype=np.float16)[:, None, None]
    patches.flush()
    del patches
    table = pd.DataFrame({"patch_file": "p.npy", "patch_index": np.arange(60000), "label": 1, "advancement": 0.5})
    store = PatchStore(root=tmp_path)
    process = psutil.Process()
    before = process.memory_info().rss
    total = 0.0
    for batch, _, _, rows in batches(table, store, 512, shuffle=True, seed=1):
        np.testing.assert_array_equal(batch[:, 0, 0], rows.astype(np.float16).astype(np.float32))
        total += float(batch.sum())
    grown = process.memory_info().rss - before
    assert total > 0
    assert grown < 40e6, f"resident memory grew by {grown / 1e6:.0f} MB over a 123 MB file"
    store.close()


def test_a_truncated_patch_file_is_named(tmp_path):
    np.save(tmp_path / "p.npy", np.zeros((10, 8, 8), np.float16))
    data = (tmp_path / "p.npy").read_bytes()
    (tmp_path / "p.npy").write_bytes(data[:-100])
    from traversability.errors import InputError

    with pytest.raises(InputError, match="p.npy: truncated"):
        PatchStore(root=tmp_path).gather(np.array(["p.npy"]), np.array([0]))


def test_a_store_of_declared_files_refuses_any_other(tmp_path):
    from traversability.errors import InputError

    for name in ("a.npy", "b.npy"):
        np.save(tmp_path / name, np.full((4, 8, 8), 1.0, np.float16))
    store = PatchStore(["a.npy", "./sub/../a.npy"], root=tmp_path)  # the rule's inputs, spelled as Snakemake may
    assert store.gather(np.array(["a.npy", "a.npy"]), np.array([3, 0])).shape == (2, 8, 8)
    with pytest.raises(InputError, match=r"^b\.npy: .* not among the rule's inputs"):
        store.gather(np.array(["a.npy", "b.npy"]), np.array([0, 1]))
    assert PatchStore(root=tmp_path).gather(np.array(["b.npy"]), np.array([1])).shape == (1, 8, 8)  # library use
    store.close()


def test_a_store_given_one_path_instead_of_a_list_says_so(tmp_path):
    with pytest.raises(TypeError, match="list of patch files"):
        PatchStore(str(tmp_path))
