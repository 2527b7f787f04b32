import numpy as np
import pandas as pd

from traversability.baselines import hog_features, run_baseline
from traversability.dataset import PatchStore


def test_hog_features_and_baselines_on_separable_patches(tmp_path):
    rng = np.random.default_rng(0)
    n = 300
    labels = rng.integers(0, 2, n)
    patches = rng.normal(0, 0.01, (n, 40, 40)).astype(np.float16)
    patches[labels == 0, :, 25:28] = 0.3  # a wall ahead on the blocked ones
    np.save(tmp_path / "p.npy", patches)
    table = pd.DataFrame(
        {"patch_file": "p.npy", "patch_index": np.arange(n), "label": labels, "advancement": labels * 0.5}
    )
    assert hog_features(patches[:2].astype(np.float32)).shape[0] == 2
    train, test = table.iloc[:200].reset_index(drop=True), table.iloc[200:].reset_index(drop=True)
    store = PatchStore(root=tmp_path)
    majority = run_baseline("majority", train, {"test": test}, store)
    assert majority["test"]["roc_auc"] == 0.5
    forest = run_baseline("hog_rf", train, {"test": test}, store)
    assert forest["test"]["roc_auc"] > 0.9
    # the threaded features are the same features: the forest (seeded) scores the same
    threaded = run_baseline("hog_rf", train, {"test": test}, store, threads=2)
    assert threaded["test"] == forest["test"]
