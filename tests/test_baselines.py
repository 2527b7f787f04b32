import numpy as np
import pandas as pd
from skimage.feature import hog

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


def test_the_batched_hog_is_skimages_hog_of_each_patch():
    rng = np.random.default_rng(1)
    patches = rng.normal(0, 0.05, (150, 74, 74)).astype(np.float32)
    patches[0] = 0.0  # flat: no gradient
    patches[1, :, :40] = 0.3  # a wall across: gradients of exactly 0 and 180 degrees
    patches[2, :40, :] = 0.3  # a wall along: 90 degrees
    patches[3] = np.round(patches[3], 1)  # terraces: many equal gradients on the bin edges
    expected = np.stack(
        [hog(p, orientations=6, pixels_per_cell=(8, 8), cells_per_block=(3, 3), feature_vector=True) for p in patches]
    )
    got = hog_features(patches)  # more than one chunk
    assert got.shape == expected.shape == (150, 7 * 7 * 3 * 3 * 6)
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-6)
    np.testing.assert_allclose(
        hog_features(patches[:5].astype(np.float16)), hog_features(patches[:5].astype(np.float16).astype(np.float32))
    )
