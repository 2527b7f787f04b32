import torch

from traversability.augment import Augmenter, AugmentSpec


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
