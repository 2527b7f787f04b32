import pytest
import torch

from traversability.augment import Augmenter, AugmentSpec


@pytest.fixture(autouse=True)
def seeded():
    """The tests' input heights come from torch's global generator: the same draws whatever ran
    before in the process (an unseeded draw once made the gap test's margin fail)."""
    torch.manual_seed(0)


def test_augmentation_keeps_shape_flattens_pixels_and_is_gentler_on_traversable_patches():
    spec = AugmentSpec(p_dropout=1.0, p_noise=1.0, noise_images=8)
    augment = Augmenter(spec, 40, 0.02, seed=0)
    x = torch.full((64, 1, 40, 40), 0.1)
    labels = torch.tensor([0, 1] * 32)
    y = augment(x, labels)
    assert y.shape == x.shape and not torch.equal(x, y)
    flattened = (y.abs() < 0.06).float().mean()  # dropped pixels sit near 0 plus noise
    assert 0.02 < flattened < 0.5
    kept = y[(y - 0.1).abs() < 0.07]
    assert len(kept) > 0
    spread = [(y[labels == k] - 0.1)[(y[labels == k] - 0.1).abs() < 0.09].std() for k in (0, 1)]
    assert spread[1] < spread[0]  # less noise on traversable patches


def test_no_augmentation_when_probabilities_are_zero():
    augment = Augmenter(AugmentSpec(p_dropout=0.0, p_noise=0.0, noise_images=2), 20, 0.02)
    x = torch.randn(8, 1, 20, 20)
    assert torch.equal(augment(x, torch.zeros(8, dtype=torch.long)), x)


def test_the_mirror_reverses_the_lateral_axis_of_about_its_share_of_patches():
    augment = Augmenter(AugmentSpec(p_dropout=0.0, p_noise=0.0, noise_images=2, p_mirror=0.5), 20, 0.02, seed=3)
    x = torch.randn(400, 1, 20, 20)
    y = augment(x, torch.zeros(400, dtype=torch.long))
    mirrored = torch.tensor([torch.equal(a, b.flip(-2)) for a, b in zip(y, x)])
    untouched = torch.tensor([torch.equal(a, b) for a, b in zip(y, x)])
    assert bool((mirrored ^ untouched).all())  # each patch either mirrored (rows reversed: left <-> right) or not
    assert 150 < int(mirrored.sum()) < 250


def _map_errors(**fields):
    spec = AugmentSpec(p_dropout=0.0, p_noise=0.0, noise_images=2, **fields)
    return Augmenter(spec, 40, 0.02, seed=1, sensor=(19.5, 10.0))


def test_map_noise_has_the_drawn_spread_and_leaves_the_patch_relative_to_the_noisy_sensor_cell():
    augment = _map_errors(p_map_noise=1.0, map_noise=(0.03, 0.03), map_noise_cell=(1, 1))
    x = torch.zeros((64, 1, 40, 40))
    y = augment(x, torch.zeros(64, dtype=torch.long))
    # white noise of 3 cm within each patch, the whole patch offset by the noise at the sensor
    # (the mean of its two cells), so that the sensor's height is 0
    assert abs(float(y.std(dim=(-2, -1)).mean()) - 0.03) < 0.001
    assert float(y.mean(dim=(-2, -1)).abs().max()) > 0.005
    assert float(((y[..., 19, 10] + y[..., 20, 10]) / 2).abs().max()) < 1e-6


def test_blocky_map_noise_is_constant_over_its_cells():
    augment = _map_errors(p_map_noise=1.0, map_noise=(0.02, 0.02), map_noise_cell=(4, 4))
    y = augment(torch.zeros((8, 1, 40, 40)), torch.zeros(8, dtype=torch.long))
    changes = (y[..., :, 1:] != y[..., :, :-1]).float().mean()
    assert 0.15 < float(changes) < 0.35  # a change every fourth column, not every column


def test_a_registration_step_raises_one_side_of_a_line_by_at_most_its_height():
    augment = _map_errors(p_map_step=1.0, map_step=(0.02, 0.02))
    y = augment(torch.zeros((32, 1, 40, 40)), torch.zeros(32, dtype=torch.long))
    for patch in y[:, 0]:
        levels = torch.unique(torch.round(patch * 1e4))
        assert len(levels) <= 2  # two levels, 2 cm apart, one of them the sensor's (0)
        assert float(patch.max() - patch.min()) in (0.0, pytest.approx(0.02, abs=1e-6))
    assert float((y.amax(dim=(1, 2, 3)) - y.amin(dim=(1, 2, 3)) > 0.019).float().mean()) > 0.5


def test_filled_gaps_smooth_a_share_of_the_patch_and_keep_the_rest():
    augment = _map_errors(p_map_gap=1.0, map_gap=(0.2, 0.2), map_gap_cell=(4, 4))
    x = torch.randn((16, 1, 40, 40)) * 0.05
    y = augment(x, torch.zeros(16, dtype=torch.long))
    # where the sensor's own cells are filled the whole patch shifts to the filled height there
    kept = (y[:, 0, 19:21, 10] == x[:, 0, 19:21, 10]).all(dim=-1)
    assert 0 < int(kept.sum()) < 16
    changed = (y[kept] != x[kept]).float().mean()
    assert 0.1 < float(changed) < 0.3  # about a fifth of the cells
    filled = y[kept] != x[kept]
    # filled with smoothed heights: a 9 px box filter of this noise spreads a ninth as much
    assert float(y[kept][filled].std()) < 0.5 * float(x[kept][filled].std())


def test_map_errors_are_off_by_default_and_deterministic_for_a_seed():
    x = torch.randn((8, 1, 40, 40))
    labels = torch.zeros(8, dtype=torch.long)
    assert torch.equal(_map_errors()(x, labels), x)
    fields = dict(p_map_noise=0.5, p_map_step=0.5, p_map_gap=0.5)
    assert torch.equal(_map_errors(**fields)(x, labels), _map_errors(**fields)(x, labels))


@pytest.mark.parametrize("kind", ["p_map_noise", "p_map_step", "p_map_gap"])
def test_each_map_error_changes_about_its_share_of_patches_and_no_other(kind):
    # the errors are computed over the picked patches only: the others come back bit for bit,
    # not as themselves plus a zero error made relative to its sensor cell
    spec = AugmentSpec(p_dropout=0.0, p_noise=0.0, noise_images=2, **{kind: 0.3})
    x = torch.randn(400, 1, 32, 32) * 0.05
    y = Augmenter(spec, 32, 0.02, seed=1)(x, torch.ones(400, dtype=torch.long))
    changed = (y != x).flatten(1).any(dim=1)
    assert 0.2 < changed.float().mean() < 0.4, changed.float().mean()


def test_the_gaps_box_filter_is_the_mean_of_each_window_edges_replicated():
    import torch.nn.functional as F

    from traversability.augment import _box_filter

    x = torch.randn(3, 1, 20, 17, generator=torch.Generator().manual_seed(0)) * 0.05
    for k in (3, 9):
        expected = F.avg_pool2d(F.pad(x, (k // 2,) * 4, mode="replicate"), k, stride=1)
        torch.testing.assert_close(_box_filter(x, k), expected, atol=1e-7, rtol=0)
