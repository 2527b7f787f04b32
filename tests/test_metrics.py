"""Metrics on probabilities, and the repeatability of labels (benchmarks/label_noise.py)."""

import numpy as np
import pytest

from traversability.metrics import classification_metrics, reliability, repeat_agreement, repeat_ceiling_auc

nan = np.nan


def test_the_roc_auc_is_on_probabilities_with_labels_first():
    scores = classification_metrics([0, 0, 1, 1], [0.1, 0.4, 0.35, 0.8])
    assert scores["roc_auc"] == pytest.approx(0.75)  # swapped arguments would give 0.25
    assert scores["accuracy"] == pytest.approx(0.75)


def test_labels_that_always_repeat_have_full_agreement_and_a_perfect_ceiling():
    labels = [[1, 1, 1, nan], [0, 0, 0, 0], [1, 1, nan, nan]]
    assert repeat_agreement(labels) == 1.0
    assert repeat_ceiling_auc(labels) == 1.0


def test_coin_flip_labels_have_a_chance_ceiling():
    labels = np.random.default_rng(0).integers(0, 2, (4000, 4)).astype(float)
    assert repeat_agreement(labels) == pytest.approx(0.5, abs=0.02)
    assert repeat_ceiling_auc(labels) == pytest.approx(0.5, abs=0.03)


def test_agreement_counts_pairs_and_skips_unfinished_repeats():
    # pose 1: pairs (1,1) same, (1,0) x2 differ -> 1 of 3; pose 2: one finished repeat, no pair
    assert repeat_agreement([[1, 1, 0], [1, nan, nan]]) == pytest.approx(1 / 3)
    assert np.isnan(repeat_agreement([[1, nan], [nan, 0]]))
    assert np.isnan(repeat_ceiling_auc([[1, 1], [1, 1]]))  # one class only


def test_calibrated_probabilities_have_zero_expected_calibration_error():
    # 4 patches at 0.25 of which 1 traversable, 4 at 0.75 of which 3: each bin as predicted
    r = reliability([1, 0, 0, 0, 1, 1, 1, 0], [0.25] * 4 + [0.75] * 4)
    assert r["ece"] == pytest.approx(0.0)
    assert r["count"][2] == 4 and r["count"][7] == 4 and sum(r["count"]) == 8
    assert r["observed"][2] == pytest.approx(0.25) and r["predicted"][7] == pytest.approx(0.75)
    assert len(r["edges"]) == 11


def test_overconfident_probabilities_weigh_their_gap_by_the_bin_share():
    # the two calibrated bins above plus 4 patches at 0.95 of which only half traversable:
    # ECE = 4/12 x |0.5 - 0.95| = 0.15; 1.0 and 0.0 land in the end bins
    labels = [1, 0, 0, 0, 1, 1, 1, 0, 1, 1, 0, 0]
    r = reliability(labels, [0.25] * 4 + [0.75] * 4 + [0.95] * 4)
    assert r["ece"] == pytest.approx(0.15)
    ends = reliability([1, 0], [1.0, 0.0])
    assert ends["count"][9] == 1 and ends["count"][0] == 1 and ends["ece"] == pytest.approx(0.0)


def test_per_map_scores_rank_each_map_alone_and_leave_a_one_label_map_without_a_roc_auc():
    import pandas as pd

    from traversability.metrics import per_map_scores

    table = pd.DataFrame({"map": ["b", "b", "b", "b", "a", "a", "c"], "label": [0, 1, 0, 1, 1, 0, 1]})
    # pooled, b's scores would rank badly against a's; alone each map is ranked perfectly
    scores = [0.6, 0.9, 0.85, 0.8, 0.2, 0.1, 0.5]
    out = per_map_scores(table, scores)
    assert out == {
        "a": {"roc_auc": 1.0, "samples": 2},
        "b": {"roc_auc": 0.75, "samples": 4},
        "c": {"roc_auc": None, "samples": 1},
    }


def test_the_ceilings_interval_narrows_with_more_poses_and_repeats_for_the_same_walks():
    from traversability.metrics import repeat_ceiling_interval

    rng = np.random.default_rng(4)

    def walks(poses):  # a pose's walks agree 85 % of the time with its own chance of success
        p = rng.uniform(0, 1, poses)
        return (rng.uniform(0, 1, (poses, 3)) < np.where(p > 0.5, 0.9, 0.1)[:, None]).astype(float)

    few, many = walks(30), walks(300)
    low, high = repeat_ceiling_interval(few)
    assert low < repeat_ceiling_auc(few) < high
    many_low, many_high = repeat_ceiling_interval(many)
    assert many_high - many_low < (high - low) / 2  # ten times the poses: about a third as wide
    assert repeat_ceiling_interval(few) == (low, high)  # seeded
    assert all(np.isnan(repeat_ceiling_interval(np.ones((5, 3)))))  # one class: no interval


def test_the_ceiling_from_counts_is_scikit_learns_roc_auc_of_the_leave_one_out_scores():
    from sklearn.metrics import roc_auc_score

    rng = np.random.default_rng(3)
    for repeats in (2, 3, 5):
        labels = (rng.uniform(size=(80, repeats)) < rng.uniform(size=(80, 1))).astype(float)
        labels[rng.uniform(size=labels.shape) < 0.15] = np.nan  # walks that did not finish
        targets, scores = [], []
        for row in labels:
            done = row[np.isfinite(row)]
            if len(done) >= 2:
                targets.extend(done)
                scores.extend((done.sum() - done) / (len(done) - 1))
        assert repeat_ceiling_auc(labels) == pytest.approx(roc_auc_score(targets, scores), abs=1e-12)
    assert np.isnan(repeat_ceiling_auc(np.empty((0, 3))))
    assert np.isnan(repeat_ceiling_auc([[1.0, np.nan], [0.0, np.nan]]))  # no pose with two walks


def test_a_score_over_few_runs_is_as_coarse_as_its_runs_not_its_patches():
    from sklearn.metrics import roc_auc_score

    from traversability.metrics import grouped_roc_auc_interval

    rng = np.random.default_rng(0)
    runs = 30
    labels = rng.integers(0, 2, runs).astype(float)
    scores = np.clip(labels * 0.3 + rng.normal(0.35, 0.2, runs), 0, 1)
    low, high = grouped_roc_auc_interval(labels, scores, np.arange(runs))
    assert low < roc_auc_score(labels, scores) < high and high - low > 0.1
    # each run a stretch of 50 poses of one fate: the interval is the runs' own, not narrower
    stretch = np.repeat(np.arange(runs), 50)
    repeated = grouped_roc_auc_interval(labels[stretch], scores[stretch], stretch)
    assert repeated == pytest.approx((low, high), abs=1e-12)
    # ... where a bootstrap of the patches, each its own group, would call it sharp
    patches = grouped_roc_auc_interval(labels[stretch], scores[stretch], np.arange(len(stretch)))
    assert patches[1] - patches[0] < (high - low) / 4
    # more runs narrow it; a perfect ranking has no spread; one run gives none at all
    more = rng.integers(0, 2, 30 * runs).astype(float)
    wide_low, wide_high = grouped_roc_auc_interval(
        more, np.clip(more * 0.3 + rng.normal(0.35, 0.2, len(more)), 0, 1), np.arange(len(more))
    )
    assert wide_high - wide_low < (high - low) / 3
    assert grouped_roc_auc_interval(labels, labels, np.arange(runs)) == (1.0, 1.0)
    assert np.isnan(grouped_roc_auc_interval(labels, scores, np.zeros(runs))).all()
    # a NaN score is left out: the interval is that of the other runs
    with_nan = scores.copy()
    with_nan[0] = np.nan
    kept = grouped_roc_auc_interval(labels, with_nan, np.arange(runs))
    assert kept == grouped_roc_auc_interval(labels[1:], scores[1:], np.arange(1, runs))
    with pytest.raises(ValueError, match="0 or 1"):
        grouped_roc_auc_interval(labels * 2, scores, np.arange(runs))


def test_the_grouped_interval_is_the_naive_bootstrap_of_the_same_draws():
    from sklearn.metrics import roc_auc_score

    from traversability.metrics import grouped_roc_auc_interval

    rng = np.random.default_rng(3)
    group = rng.integers(0, 15, 400)  # 15 runs of unequal length, ties in the scores
    labels = (rng.random(15)[group] + rng.normal(0, 0.3, 400) > 0.5).astype(float)
    scores = np.round(labels * 0.2 + rng.random(400), 2)
    keys = np.array([f"run{g}" for g in group])
    names = list(dict.fromkeys(keys))  # the order in which the function numbers the groups
    draws, draw = [], np.random.default_rng(0)
    for _ in range(200):
        picked = draw.integers(0, len(names), len(names))
        rows = np.concatenate([np.flatnonzero(keys == names[k]) for k in picked])
        if 0 < labels[rows].mean() < 1:
            draws.append(roc_auc_score(labels[rows], scores[rows]))
    expected = np.percentile(draws, [2.5, 97.5])
    assert grouped_roc_auc_interval(labels, scores, keys) == pytest.approx(tuple(expected), abs=1e-12)
