"""Feature space, Grad-CAM and the interpretation figures, on small random patches and
untrained models (no training: the checks are about shapes, ranges and localisation)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
import torch  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from torch import nn  # noqa: E402

from traversability import inference, interpret  # noqa: E402
from traversability.models import build_model  # noqa: E402
from traversability.plots import interpret as interpret_plots  # noqa: E402

SIZE = 40


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture
def patches():
    """200 random patches (40 x 40 px, metres): smooth bumps, half of them with a wall ahead."""
    rng = np.random.default_rng(0)
    out = rng.normal(0, 0.01, (200, SIZE, SIZE)).astype(np.float32)
    out[::2, :, 25:30] += 0.2
    return out


@pytest.fixture
def model():
    torch.manual_seed(0)
    return build_model("microresnet-7x7-se", input_size=SIZE).eval()


def labelled(ax) -> bool:
    return bool(ax.get_xlabel() and ax.get_ylabel())


def assert_labelled_figure(fig):
    assert isinstance(fig, Figure)
    assert any(labelled(ax) for ax in fig.axes)


@pytest.mark.parametrize("name", ["microresnet-7x7-se", "microresnet-3x3", "original", "dense-microresnet-w8"])
def test_logits_from_features_reproduce_the_forward_pass(name):
    # Grad-CAM differentiates the rest of the network from the maps: it must be that network
    torch.manual_seed(0)
    size = 78 if name.startswith("dense") else SIZE  # three valid blocks at 5 px need 67 px or more
    net = build_model(name, input_size=size).eval()
    x = torch.randn(4, 1, size, size)
    with torch.no_grad():
        assert torch.allclose(interpret.logits_from_features(net, net.features(x)), net(x), atol=1e-5)


def test_embed_features_shape_and_mode(model, patches):
    model.train()
    features = inference.embed_features(model, patches[:30], batch_size=8)
    assert features.shape == (30, 128) and features.dtype == np.float32
    assert model.training  # the caller's mode is restored
    with torch.no_grad():
        model.eval()
        expected = model.embed(torch.from_numpy(patches[:3]).unsqueeze(1)).numpy()
    np.testing.assert_allclose(features[:3], expected, atol=1e-5)


def test_grad_cam_maps_have_the_patch_shape_and_range(model, patches):
    before = [p.grad for p in model.parameters()]
    cams = interpret.grad_cam(model, patches[:6], batch_size=4)
    assert cams.shape == (6, SIZE, SIZE) and cams.dtype == np.float32
    assert np.all(cams >= 0) and np.all(cams <= 1)
    assert cams[0].max() - cams[0].min() > 0.5  # a patch with a wall: not constant
    assert all(p.grad is None for p in model.parameters()) and all(b is None for b in before)
    assert torch.is_grad_enabled()  # grad mode is left as it was
    assert interpret.grad_cam(model, np.zeros((1, SIZE, SIZE), np.float32)).max() == 0  # flat: nothing to point at


class RightHalfNet(nn.Module):
    """Sees only the right half of the patch: features = positive strided convolution of the
    masked input, then MicroResNet's activation, pooling and a head favouring class 1."""

    def __init__(self):
        super().__init__()
        self.conv = nn.Conv2d(1, 4, 4, stride=4, bias=False)
        with torch.no_grad():
            self.conv.weight.copy_(torch.rand_like(self.conv.weight) + 0.1)
        self.act = nn.LeakyReLU(0.1, inplace=True)
        self.pool = nn.AdaptiveAvgPool2d(1)
        self.fc = nn.Linear(4, 2)
        with torch.no_grad():
            self.fc.weight.copy_(torch.tensor([[-1.0] * 4, [1.0, 2.0, 0.5, 1.5]]))

    def features(self, x):
        mask = torch.zeros_like(x)
        mask[..., x.shape[-1] // 2 :] = 1
        return self.conv(x * mask)

    def embed(self, x):
        return torch.flatten(self.pool(self.act(self.features(x))), 1)

    def forward(self, x):
        return self.fc(self.embed(x))


def test_grad_cam_points_at_what_the_model_sees(patches):
    torch.manual_seed(1)
    net = RightHalfNet().eval()
    x = np.abs(patches[:8]) + 0.01  # positive heights: the right half raises the class-1 logit
    cams = interpret.grad_cam(net, x)
    half = SIZE // 2
    left, right = cams[:, :, : half - 2].mean(), cams[:, :, half + 2 :].mean()
    assert right > 0.2 and left < 0.05 and right > 5 * left


def test_grad_cam_of_micro_resnet_stays_out_of_a_masked_half():
    # the same localisation through an untrained MicroResNet whose input is masked to the right
    # half; 80 px patches, so that its last maps (5 x 5) resolve the halves
    size = 80
    torch.manual_seed(0)
    inner = build_model("microresnet-7x7-se", input_size=size).eval()

    class Masked(nn.Module):
        def __init__(self):
            super().__init__()
            self.inner, self.act, self.pool, self.fc = inner, inner.act, inner.pool, inner.fc

        def features(self, x):
            mask = torch.zeros_like(x)
            mask[..., x.shape[-1] // 2 :] = 1
            return self.inner.features(x * mask)

    x = np.random.default_rng(0).normal(0, 0.01, (10, size, size)).astype(np.float32)
    x[::2, :, 50:60] += 0.2
    # either class: what Grad-CAM marks must lie where the model looks
    cams = np.concatenate([interpret.grad_cam(Masked(), x, target_class=c) for c in (0, 1)])
    quarter = size // 4
    assert cams[:, :, -quarter:].mean() > 0.1
    assert cams[:, :, -quarter:].mean() > 10 * cams[:, :, :quarter].mean()


def test_feature_space_shapes_variance_and_exemplars(model, patches):
    labels = (np.arange(200) % 2 == 0).astype(int)
    features = inference.embed_features(model, patches)
    space = interpret.feature_space(features[:150], labels[:150], features[150:], labels[150:], k=10, seed=0)
    assert space.train_xy.shape == (150, 2) and space.test_xy.shape == (50, 2)
    ratio = space.explained_variance_ratio
    assert ratio.shape == (2,) and ratio[0] >= ratio[1] > 0 and ratio.sum() <= 1 + 1e-9
    for exemplars, n, clusters in (
        (space.train_exemplars, 150, space.train_clusters),
        (space.test_exemplars, 50, space.test_clusters),
    ):
        assert exemplars.dtype.kind == "i" and np.all((exemplars >= 0) & (exemplars < n))
        assert len(np.unique(exemplars)) == len(exemplars)
        # one exemplar per (non-empty) cluster, each a member of its cluster
        assert len(np.unique(clusters[exemplars])) == len(exemplars)
    assert len(space.train_exemplars) == 10
    np.testing.assert_array_equal(space.test_clusters[space.test_exemplars], space.test_exemplar_clusters)
    # each train exemplar is its cluster's member nearest the centre
    centres = space.kmeans.cluster_centers_
    for c, index in zip(space.train_clusters[space.train_exemplars], space.train_exemplars):
        members = np.flatnonzero(space.train_clusters == c)
        distance = ((features[members] - centres[c]) ** 2).sum(1)
        assert index == members[np.argmin(distance)]


def test_feature_space_with_fewer_patches_than_clusters():
    rng = np.random.default_rng(0)
    space = interpret.feature_space(
        rng.normal(size=(8, 5)), np.arange(8) % 2, rng.normal(size=(3, 5)), np.arange(3) % 2, k=50
    )
    assert len(space.train_exemplars) == 8


def test_select_examples_on_a_hand_made_table():
    table = pd.DataFrame(
        {"label": [1, 1, 0, 0, 1, 0, 1, 0], "probability": [0.99, 0.7, 0.05, 0.45, 0.1, 0.95, 0.35, 0.58]}
    )
    groups = interpret.select_examples(table, n=3)
    np.testing.assert_array_equal(groups["best"], [0, 2, 1])  # 0.49, 0.45, 0.20 from 0.5
    np.testing.assert_array_equal(groups["worst"], [5, 4, 6])  # 0.45, 0.40, 0.15
    np.testing.assert_array_equal(groups["false_positives"], [5, 7])
    np.testing.assert_array_equal(groups["false_negatives"], [4, 6])
    labels, predicted = table["label"].to_numpy(), table["probability"].to_numpy() > 0.5
    assert np.all(predicted[groups["best"]] == labels[groups["best"]])
    assert np.all(predicted[groups["worst"]] != labels[groups["worst"]])
    assert len(interpret.select_examples(table.iloc[[0, 2]], n=3)["worst"]) == 0


def test_select_examples_take_one_pose_per_run_before_a_second():
    # run 0 holds the four most confident correct rows; runs 1 and 2 one each, less confident
    table = pd.DataFrame(
        {
            "map": ["a"] * 6,
            "texture": "none",
            "spawn": "random",
            "run": [0, 0, 0, 0, 1, 2],
            "label": [1, 1, 1, 1, 1, 0],
            "probability": [0.99, 0.98, 0.97, 0.96, 0.8, 0.3],
        }
    )
    best = interpret.select_examples(table, n=4)["best"]
    np.testing.assert_array_equal(best, [0, 4, 5, 1])  # each run's best, then run 0's second
    table["map"] = ["a", "b", "c", "d", "e", "f"]  # every row its own run: by confidence only
    np.testing.assert_array_equal(interpret.select_examples(table, n=4)["best"], [0, 1, 2, 3])


def test_balanced_sample():
    labels = np.array([0] * 10 + [1] * 90)
    rows = interpret.balanced_sample(labels, 40, seed=0)
    assert np.sum(labels[rows] == 0) == 10 and np.sum(labels[rows] == 1) == 20
    assert len(np.unique(rows)) == len(rows) and np.all(np.diff(rows) > 0)


def test_figure_functions_return_labelled_figures(model, patches):
    labels = (np.arange(200) % 2 == 0).astype(int)
    features = inference.embed_features(model, patches)
    space = interpret.feature_space(features[:150], labels[:150], features[150:], labels[150:], k=8)
    ratio = space.explained_variance_ratio
    assert_labelled_figure(interpret_plots.feature_scatter(space.train_xy, space.train_labels, ratio, "train"))
    assert_labelled_figure(interpret_plots.feature_density(space.test_xy, space.test_labels, ratio, "test"))
    assert_labelled_figure(
        interpret_plots.exemplar_figure(
            space.train_xy, space.train_labels, space.train_exemplars, patches[:150][space.train_exemplars], ratio
        )
    )
    cams = interpret.grad_cam(model, patches[:4])
    fig = interpret_plots.grad_cam_figure(patches[:4], cams, 0.02, 0.3, labels[:4], np.linspace(0.1, 0.9, 4), ncols=2)
    assert_labelled_figure(fig)
    assert sum(ax.name == "3d" for ax in fig.axes) == 4
    assert_labelled_figure(interpret_plots.grad_cam_figure(patches[:0], cams[:0], 0.02, 0.3))


class ArrayStore:
    """A PatchStore stand-in: one in-memory array per file name."""

    def __init__(self, arrays):
        self.arrays = arrays

    def gather(self, files, indices):
        return np.stack([self.arrays[f][i] for f, i in zip(files, indices)]).astype(np.float32)


def split_table(n, patch_file, map_name, labels):
    return pd.DataFrame(
        {
            "map": map_name,
            "texture": "none",
            "spawn": "grid",
            "run": 0,
            "t": np.arange(n) * 0.1,
            "advancement": labels * 0.3,
            "label": labels.astype(np.int8),
            "patch_file": patch_file,
            "patch_index": np.arange(n),
        }
    )


def test_interpretation_figures_end_to_end(model, patches):
    labels = (np.arange(200) % 2 == 0).astype(int)
    store = ArrayStore({"train.npy": patches[:120], "test.npy": patches[120:]})
    train = split_table(120, "train.npy", "bumps", labels[:120])
    test = split_table(80, "test.npy", "rocks", labels[120:])
    meta = {"task": "classification", "patch": {"resolution": 0.02, "behind": 0.3, "ahead": 0.5, "size": SIZE}}
    # the evaluate rule's predictions: no patch_file, other splits mixed in, shuffled
    probability = np.linspace(0.01, 0.99, 80)
    predictions = pd.concat(
        [
            test.drop(columns=["patch_file"]).assign(split="test", probability=probability),
            train.drop(columns=["patch_file"]).assign(split="val", probability=0.5),
        ]
    )
    predictions = predictions.sample(frac=1, random_state=0)
    figures = interpret.interpretation_figures(
        model, meta, train, test, predictions, store, sample=60, k=6, n_examples=4
    )
    titles = list(figures)
    assert len(titles) == 10 and titles[0].startswith("Feature space") and titles[-1] == "Grad-CAM: false negatives"
    for fig in figures.values():
        assert_labelled_figure(fig)
    plt.close("all")
    # every test patch labelled not traversable: the most confident wrong predictions are the
    # false positives, drawn once under both names
    blocked = test.assign(label=0)
    figures = interpret.interpretation_figures(
        model, meta, train, blocked, probability, store, sample=60, k=6, n_examples=4
    )
    grad_cams = [t for t in figures if t.startswith("Grad-CAM")]
    assert grad_cams == ["Grad-CAM: best", "Grad-CAM: worst = false positives"], grad_cams
    plt.close("all")
    # an array parallel to the test table works too, and the model's own predictions by default
    np.testing.assert_array_equal(interpret.with_probability(test, probability)["probability"], probability)
    np.testing.assert_array_equal(interpret.with_probability(test, predictions)["probability"], probability)
    with pytest.raises(ValueError, match="79 predictions for 80"):
        interpret.with_probability(test, probability[1:])
    assert (
        len(interpret.interpretation_figures(model, meta, train, test, None, store, sample=10, k=3, n_examples=1)) >= 8
    )
    with pytest.raises(ValueError, match="no prediction"):
        interpret.with_probability(test, predictions[predictions["patch_index"] != 3])


def test_spread_boxes_leaves_no_overlap_and_isolated_boxes_alone():
    rng = np.random.default_rng(0)
    crowd = rng.normal(300, 40, size=(40, 2))  # 40 boxes of 50 px around one point
    lonely = np.array([[950.0, 950.0]])
    centres = np.concatenate([crowd, lonely, crowd[:1]])  # one exact duplicate too
    placed = interpret_plots.spread_boxes(centres, 50.0, (0, 1000, 0, 1000))
    gaps = np.abs(placed[:, None, :] - placed[None, :, :]).max(axis=2)
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() >= 50.0 - 1e-9  # no two squares overlap
    assert ((placed >= 25) & (placed <= 975)).all()  # all inside the bounds
    np.testing.assert_array_equal(placed[40], lonely[0])  # nothing near it: not moved
    narrow = interpret_plots.spread_boxes([[5.0, 50.0]], 50.0, (0, 20, 0, 100))  # bounds narrower than a box
    np.testing.assert_array_equal(narrow, [[10.0, 50.0]])
