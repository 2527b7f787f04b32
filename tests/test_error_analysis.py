"""The error analysis: descriptors of constructed patches whose answers are known, the binned
error table on synthetic predictions, the walks against the model, and its report section."""

import numpy as np
import pandas as pd
import pytest

from traversability import error_analysis
from traversability.config import analysed_maps
from traversability.error_analysis import (
    error_concentration,
    error_distributions,
    error_table,
    patch_descriptors,
    walk_poses,
    walks_against_model,
)

BEHIND, RESOLUTION, SIZE = 0.71, 0.02, 74  # Krock's patch geometry


def plane(slope_deg: float, uphill_deg: float) -> np.ndarray:
    """A patch of a plane rising ``slope_deg`` towards ``uphill_deg`` from the heading
    (counter-clockwise: 90 is the robot's left, row 0), zero under the pose sensor."""
    u = (np.arange(SIZE) + 0.5) * RESOLUTION - BEHIND
    v = (SIZE / 2 - np.arange(SIZE) - 0.5) * RESOLUTION
    uu, vv = np.meshgrid(u, v)
    a = np.radians(uphill_deg)
    return np.tan(np.radians(slope_deg)) * (np.cos(a) * uu + np.sin(a) * vv)


@pytest.mark.parametrize(
    ("slope", "uphill", "heading"),
    [(10, 0, 0), (10, 180, 180), (20, 60, 60), (15, -90, 90), (5, -135, 135)],
)
def test_a_plane_gives_its_slope_and_the_angle_of_the_heading_against_its_gradient(slope, uphill, heading):
    d = patch_descriptors(plane(slope, uphill)[None], BEHIND, RESOLUTION).iloc[0]
    assert d["slope_deg"] == pytest.approx(slope, abs=1e-6)
    assert d["heading_deg"] == pytest.approx(heading, abs=1e-6)
    assert d["roughness_m"] == pytest.approx(0, abs=1e-9)
    # a plane's steepest change across 2 px along the heading
    expected = 2 * RESOLUTION * np.tan(np.radians(slope)) * abs(np.cos(np.radians(uphill)))
    assert d["step_m"] == pytest.approx(expected, abs=1e-9)


def test_a_step_of_10_cm_is_a_largest_step_of_10_cm():
    patch = np.zeros((SIZE, SIZE))
    patch[:, 45:] = 0.10
    d = patch_descriptors(patch, BEHIND, RESOLUTION).iloc[0]
    assert d["step_m"] == pytest.approx(0.10)
    ahead = patch_descriptors(patch, BEHIND, RESOLUTION, region="ahead").iloc[0]
    assert ahead["step_m"] == pytest.approx(0.10)


def test_flat_noise_gives_its_roughness_and_no_heading():
    rng = np.random.default_rng(0)
    patches = rng.normal(0, 0.01, (3, SIZE, SIZE))
    d = patch_descriptors(patches, BEHIND, RESOLUTION)
    assert d["roughness_m"].to_numpy() == pytest.approx(0.01, rel=0.03)
    assert (d["slope_deg"] < error_analysis.FLAT_SLOPE_DEG).all()
    assert d["heading_deg"].isna().all()  # a flat patch's uphill direction is noise


def test_the_ground_ahead_only_sees_the_slope_past_the_pose_sensor():
    patch = np.maximum(plane(20, 0), 0)  # flat behind the sensor, a 20° ramp from it on
    whole = patch_descriptors(patch, BEHIND, RESOLUTION).iloc[0]
    ahead = patch_descriptors(patch, BEHIND, RESOLUTION, region="ahead").iloc[0]
    assert ahead["slope_deg"] == pytest.approx(20, abs=0.5) and whole["slope_deg"] < 18
    assert ahead["roughness_m"] < whole["roughness_m"]
    with pytest.raises(ValueError, match="region"):
        patch_descriptors(patch, BEHIND, RESOLUTION, region="behind")


def test_a_patch_with_a_hole_has_no_descriptors():
    patch = plane(10, 0)
    patch[3, 3] = np.nan
    d = patch_descriptors(np.stack([patch, plane(10, 0)]), BEHIND, RESOLUTION)
    assert d.iloc[0].isna().all() and d.iloc[1].notna().all()


def synthetic() -> pd.DataFrame:
    """40 patches: gentle ones (slope 2°) all right, steep ones (slope 22°) half wrong."""
    gentle = pd.DataFrame({"slope_deg": 2.0, "label": [1] * 10 + [0] * 10, "probability": [0.9] * 10 + [0.1] * 10})
    steep = pd.DataFrame(
        {
            "slope_deg": 22.0,
            "label": [1] * 10 + [0] * 10,
            # 5 false negatives, 5 false positives
            "probability": [0.8] * 5 + [0.3] * 5 + [0.2] * 5 + [0.7] * 5,
        }
    )
    table = pd.concat([gentle, steep], ignore_index=True)
    for descriptor in ("roughness_m", "step_m", "heading_deg"):
        table[descriptor] = 0.001
    return table


def test_the_error_table_bins_the_errors_by_a_descriptor():
    table = error_table(synthetic(), "slope_deg")
    assert table["bin"].tolist() == ["0–2 °", "20–25 °"]  # empty bins are left out (a bin holds its top edge)
    gentle, steep = table.iloc[0], table.iloc[1]
    assert gentle["patches"] == 20 and gentle["error_rate"] == 0 and gentle["roc_auc"] == 1.0
    assert steep["patches"] == 20 and steep["traversable"] == 0.5 and steep["error_rate"] == 0.5
    assert steep["false_positive"] == 0.25 and steep["false_negative"] == 0.25
    assert steep["share_of_errors"] == 1.0
    assert steep["roc_auc"] == 0.75  # of the 100 (positive, negative) pairs only (0.3, 0.7) is out of order
    one_class = error_table(synthetic().query("label == 1"), "slope_deg")
    assert one_class["roc_auc"].isna().all()
    assert error_table(synthetic(), "step_m")["bin"].tolist() == ["0–1 cm"]  # metres binned, named in cm


def test_the_misclassified_patches_lie_on_the_steep_side():
    table = synthetic()
    distributions = error_distributions(table).set_index(["descriptor", "outcome"])
    assert distributions.loc[("slope_deg", "false positive"), "median"] == 22.0
    assert distributions.loc[("slope_deg", "correct"), "patches"] == 30
    bins = error_table(table, "slope_deg")
    concentration = error_concentration(table, bins, least=10).set_index("descriptor")
    slope = concentration.loc["slope_deg"]
    assert slope["error_auc"] > 0.8 and slope["worst_bin"] == "20–25 °" and slope["worst_bin_error_rate"] == 0.5
    assert concentration.loc["roughness_m", "error_auc"] == 0.5  # a constant descriptor tells nothing
    assert slope["median_false_positive"] == slope["median_false_negative"] == 22.0


def test_the_walks_tell_model_errors_from_label_noise():
    keys = {"split": "test", "map": "quarry", "texture": "none", "spawn": "random", "run": 0}
    walked = pd.DataFrame(
        [
            {**keys, "t": 1.0, "label": 1, "repeats": [0.5, 0.6, 0.4]},  # agree traversable, model right
            {**keys, "t": 2.0, "label": 1, "repeats": [0.5, 0.6, 0.7]},  # agree traversable, model wrong
            {**keys, "t": 3.0, "label": 1, "repeats": [0.0, 0.1, 0.05]},  # agree not: the label is noise
            {**keys, "t": 4.0, "label": 0, "repeats": [0.0, 0.5, np.nan]},  # disagree
            {**keys, "t": 5.0, "label": 0, "repeats": [0.0, np.nan, np.nan]},  # one walk only
        ]
    ).assign(start="under_way")
    predictions = pd.DataFrame(
        {**keys, "t": [1.0, 2.0, 3.0, 4.0, 5.0], "label": [1, 1, 1, 0, 0], "probability": [0.9, 0.2, 0.1, 0.6, 0.3]}
    )
    poses = walk_poses(walked, predictions, 0.2)
    assert poses["walks_mean"].tolist() == [1.0, 1.0, 0.0, 0.5, 0.0]
    assert poses["group"].tolist() == [
        "walks agree: traversable",
        "walks agree: traversable",
        "walks agree: not traversable",
        "walks disagree",
        "fewer than 2 walks",
    ]
    table = walks_against_model(poses).set_index("group")
    agree = table.loc["walks agree: traversable"]
    assert agree["poses"] == 2 and agree["model_wrong"] == 0.5 and agree["model_wrong_against_walks"] == 0.5
    noisy = table.loc["walks agree: not traversable"]
    assert noisy["label_against_walks"] == 1.0 and noisy["model_wrong"] == 1.0
    assert noisy["model_wrong_against_walks"] == 0.0  # the model sides with the walks, not the label
    assert np.isnan(table.loc["walks disagree", "model_wrong_against_walks"])


def test_the_analysed_maps_are_the_test_maps_and_the_real_validation_and_evaluation_maps():
    maps = {
        "bars1": {"role": "train", "kind": "bars"},
        "ridges": {"role": "validation", "kind": "dem"},
        "valleys": {"role": "validation", "kind": "eroded"},
        "quarry": {"role": "test", "kind": "dem"},
        "hills": {"role": "test", "kind": "hills"},
        "arc": {"role": "evaluation", "kind": "arc_rocks"},
        "mine": {"role": "evaluation", "kind": "file"},
    }
    assert analysed_maps(maps) == {
        "quarry": {"split": "test", "kind": "dem"},
        "hills": {"split": "test", "kind": "hills"},
        "mine": {"split": "evaluation", "kind": "file"},
        "ridges": {"split": "val", "kind": "dem"},
    }


class Store:
    """A PatchStore of two in-memory patch files."""

    def __init__(self, files):
        self.files = files

    def gather(self, files, indices):
        return np.stack([self.files[f][i] for f, i in zip(files, indices)])


def test_the_analysis_reads_each_patch_through_the_split_tables(monkeypatch):
    monkeypatch.setattr(error_analysis, "CHUNK", 3)  # several chunks
    keys = {"map": "quarry", "texture": "none", "spawn": "random", "run": 0}
    steep = [plane(25, 0) for _ in range(4)]
    gentle = [plane(3, 90) for _ in range(4)]
    store = Store({"q.npy": np.stack(steep + gentle)})
    split = pd.DataFrame({**keys, "t": np.arange(8.0), "patch_file": "q.npy", "patch_index": np.arange(8)})
    predictions = pd.concat(
        [
            split.drop(columns="patch_file").assign(
                split="test", label=[0, 0, 1, 1, 1, 1, 0, 0], probability=[0.9, 0.8, 0.7, 0.6, 0.9, 0.8, 0.1, 0.2]
            ),
            pd.DataFrame({"map": ["bars1"], "split": ["val"], "label": [1], "probability": [0.5]}),  # not analysed
        ],
        ignore_index=True,
    )
    rows = error_analysis.rows_to_describe(predictions, {"test": split}, {"quarry": "test"})
    assert len(rows) == 8 and (rows["patch_file"] == "q.npy").all()
    described = error_analysis.describe(rows, store, BEHIND, RESOLUTION)
    assert described["slope_deg"].round(6).tolist() == [25.0] * 4 + [3.0] * 4
    result = error_analysis.analyse(described, {"quarry": "dem"})
    (summary,) = result["summary"]["maps"]
    assert summary["map"] == "quarry" and summary["patches"] == 8 and summary["error_rate"] == 0.25
    assert summary["false_positive"] == 0.25 and summary["false_negative"] == 0
    slope = next(c for c in summary["concentration"] if c["descriptor"] == "slope_deg")
    assert slope["error_auc"] > 0.5  # both errors on the steep patches
    assert set(result["bins"]["descriptor"]) == set(error_analysis.DESCRIPTORS)


def test_each_bin_stands_beside_the_training_data_and_the_largest_disagreement_is_named():
    from traversability.report.error_analysis import bins_table, cross_table, lead_sentence

    # training: 6 steep patches (23°), 1 of them traversable, and 4 gentle ones (3°), all
    # traversable; the map: 200 steep patches (23°), all traversable
    store = Store({"t.npy": np.stack([plane(23, 0)] * 6 + [plane(3, 90)] * 4), "m.npy": np.stack([plane(23, 0)] * 200)})
    train = pd.DataFrame({"patch_file": "t.npy", "patch_index": np.arange(10), "label": [1, 0, 0, 0, 0, 0, 1, 1, 1, 1]})
    sample = error_analysis.training_sample(train, store, BEHIND, RESOLUTION)
    reference = error_analysis.reference_bins(sample)
    slope = reference[reference["descriptor"] == "slope_deg"].set_index("bin")
    assert slope.loc["20–25 °", "train_share"] == pytest.approx(0.6)
    assert slope.loc["20–25 °", "train_traversable"] == pytest.approx(1 / 6)
    assert slope.loc["2–4 °", "train_traversable"] == 1.0 and np.isnan(slope.loc["8–10 °", "train_traversable"])
    keys = {"split": "test", "map": "quarry", "texture": "none", "spawn": "random", "run": 0}
    rows = pd.DataFrame(
        {
            **keys,
            "t": np.arange(200.0),
            "label": 1,
            "probability": 0.3,
            "patch_file": "m.npy",
            "patch_index": np.arange(200),
        }
    )
    described = error_analysis.describe(rows, store, BEHIND, RESOLUTION)
    (entry,) = error_analysis.analyse(described, {"quarry": "dem"}, training=sample)["summary"]["maps"]
    gap = entry["disagreement"]
    assert (gap["descriptor"], gap["bin"], gap["traversable"]) == ("slope_deg", "20–25 °", 1.0)
    assert gap["train_traversable"] == pytest.approx(1 / 6) and gap["error_rate"] == 1.0
    assert "at <b>slope 20–25 °</b>: 100 % traversable on 200 patches against 17 % in training" in lead_sentence(entry)
    table = bins_table(entry["bins"])
    assert table.loc[table["bin"] == "20–25 °", "training traversable (%)"].tolist() == ["17"]
    # slope by heading: every map patch in one cell (23°, straight uphill), beside the training's
    (cell,) = entry["cross"]
    assert (cell["slope_bin"], cell["heading_bin"], cell["patches"]) == ("20–90 °", "0–60 °", 200)
    assert cell["error_rate"] == 1.0 and cell["train_share"] == pytest.approx(0.6)
    assert cell["train_traversable"] == pytest.approx(1 / 6)
    gentle = error_analysis.cross_table(sample).set_index(["slope_bin", "heading_bin"])
    assert gentle.loc[("0–4 °", "60–120 °"), "patches"] == 4 and gentle["error_rate"].isna().all()
    grid = cross_table(entry["cross"])
    assert grid.loc[0, "heading 0–60 ° (uphill)"] == "100 % (training 17 %), 100 % wrong; 200 patches"
    # without a reference the analysis and its tables are as before
    (plain,) = error_analysis.analyse(described, {"quarry": "dem"})["summary"]["maps"]
    assert plain["disagreement"] is None and "training traversable (%)" not in bins_table(plain["bins"])


def test_the_report_shows_where_the_estimator_is_wrong(tmp_path):
    from traversability.io import write_json
    from traversability.plots import error_figures, write_figures
    from traversability.report import errors_section

    rng = np.random.default_rng(1)
    n = 400
    keys = {"split": "test", "map": "quarry", "texture": "none", "spawn": "random", "run": 0}
    slope = rng.uniform(0, 30, n)
    label = (rng.uniform(size=n) > slope / 30).astype(int)
    probability = np.clip(label * 0.8 + 0.1 + rng.normal(0, 0.1 + slope / 60, n), 0, 1)  # worse when steep
    described = pd.DataFrame(
        {
            **keys,
            "t": np.arange(n, dtype=float),
            "label": label,
            "probability": probability,
            "slope_deg": slope,
            "roughness_m": rng.uniform(0, 0.03, n),
            "step_m": rng.uniform(0, 0.2, n),
            "heading_deg": rng.uniform(0, 180, n),
        }
    )
    walked = described.head(6)[["split", "map", "texture", "spawn", "run", "t", "label"]].assign(
        start="under_way", repeats=[[0.5, 0.6]] * 3 + [[0.0, 0.3]] * 3
    )
    result = error_analysis.analyse(described, {"quarry": "dem"}, walked, described, label_threshold=0.2)
    result["patches"] = described.assign(outcome=error_analysis.outcomes(described))
    figures = error_figures(result)
    assert list(figures) == [
        "quarry: error rate and ROC AUC per bin of each descriptor",
        "quarry: misclassified patches in slope × heading",
        "quarry: model probability against the walks' mean label",
    ]
    write_json(result["summary"], tmp_path / "summary.json")
    write_figures(figures, tmp_path / "figures.json")
    html = "\n".join(errors_section(tmp_path / "summary.json", tmp_path / "figures.json"))
    assert "Where the estimator is wrong" in html and "<h3>quarry (real test, kind dem)</h3>" in html
    assert "The errors gather most along <b>slope (°)</b>, at high values" in html
    assert html.count('<img alt="quarry: ') == 3
    assert "walks agree: traversable" in html
    assert errors_section(None, None) == []


def test_every_held_out_map_is_set_against_its_ceiling():
    from traversability.report import ceilings_section, ceilings_table, gap_sentence

    predictions = pd.DataFrame(
        {
            "split": ["test"] * 4 + ["val"] * 4,
            "map": ["quarry"] * 4 + ["bars1"] * 4,
            "texture": "none",
            "label": [1, 0, 1, 0] * 2,
            "probability": [0.9, 0.1, 0.4, 0.6, 0.9, 0.1, 0.8, 0.2],
        }
    )
    summary = {
        "maps": [
            {"start": "under_way", "split": "test", "map": "quarry", "texture": "none", "poses": 20}
            | {"agreement": 0.98, "ceiling_auc": 0.99, "label_auc": 0.97},
            {"start": "under_way", "split": "val", "map": "bars1", "texture": "none", "poses": 20}
            | {"agreement": 0.9, "ceiling_auc": 0.95, "label_auc": 0.9},
        ]
    }
    table = ceilings_table(predictions, summary)
    assert table["map"].tolist() == ["bars1", "quarry"]  # validation first, then test
    quarry = table.iloc[1]
    assert quarry["model ROC AUC"] == 0.75 and quarry["ceiling ROC AUC (under way)"] == 0.99
    assert quarry["gap to the ceiling"] == pytest.approx(0.24) and quarry["limited by"] == "the model"
    bars = table.iloc[0]
    assert bars["gap to the ceiling"] == pytest.approx(-0.05) and bars["limited by"].startswith("the simulator")
    html = "\n".join(ceilings_section(table))
    assert "Every held-out map against its ceiling" in html and "<td>the model</td>" in html
    assert "quarry: ROC AUC 0.75 against a ceiling of 0.99, limited by model" in gap_sentence(table)
    # with the ceiling's interval, a model inside it is at the ceiling, however far from the point
    wide = dict(summary, maps=[dict(r, ceiling_auc_low=0.7, ceiling_auc_high=1.0) for r in summary["maps"]])
    within = ceilings_table(predictions, wide)
    assert within.iloc[1]["limited by"].startswith("the simulator: the model is within the ceiling's 95 % interval")
    assert within.iloc[1]["ceiling, 95 % interval (under way)"] == "0.700–1.000"
    assert "against a ceiling of 0.99 (95 % interval 0.700–1.000), limited by simulator" in gap_sentence(within)
    few = dict(summary, maps=[dict(r, poses=8) for r in summary["maps"]])
    assert ceilings_table(predictions, few)["limited by"].tolist() == ["too few walked poses to tell (8)"] * 2
    no_walks = ceilings_table(predictions, None)
    assert gap_sentence(no_walks) == "" and gap_sentence(pd.DataFrame()) == ""
    assert no_walks["gap to the ceiling"].isna().all() and "ceiling ROC AUC (under way)" not in no_walks


def test_a_map_of_few_runs_cannot_tell_the_model_from_its_ceiling():
    from traversability.report import ceilings_table, gap_sentence

    rng = np.random.default_rng(2)
    runs = np.repeat(np.arange(12), 40)  # 12 runs, 40 poses each sharing the run's fate
    label = rng.integers(0, 2, 12)[runs]
    noisy = np.clip(label * 0.4 + rng.normal(0.3, 0.3, 12)[runs] + rng.normal(0, 0.01, len(runs)), 0, 1)
    predictions = pd.DataFrame(
        {"split": "test", "map": "quarry", "texture": "none", "spawn": "random", "run": runs}
        | {"label": label, "probability": noisy}
    )
    walked = {"start": "under_way", "split": "test", "map": "quarry", "texture": "none", "poses": 100}
    summary = {"maps": [walked | {"agreement": 0.98, "ceiling_auc": 0.99, "ceiling_auc_low": 0.97}]}
    row = ceilings_table(predictions, summary).iloc[0]
    assert row["runs"] == 12
    low, high = (float(v) for v in row["model, 95 % interval over runs"].split("–"))
    assert low < row["model ROC AUC"] < 0.97 <= high
    assert row["limited by"].startswith("the model, within what the map's runs can tell")
    assert f"(over its runs {row['model, 95 % interval over runs']})" in gap_sentence(
        ceilings_table(predictions, summary)
    )
    # the same scores over many runs: the interval narrows below the ceiling's, the model is the limit
    many = pd.concat([predictions.assign(run=predictions["run"] + 100 * k) for k in range(20)], ignore_index=True)
    row = ceilings_table(many, summary).iloc[0]
    assert row["runs"] == 240 and row["limited by"] == "the model"
    # too few runs for an interval: none, and no qualifier
    few = predictions[predictions["run"] < 5]
    row = ceilings_table(few, summary).iloc[0]
    assert row["runs"] == 5 and row["model, 95 % interval over runs"] == "–" and row["limited by"] == "the model"


def test_the_verdict_without_the_ceilings_interval_still_weighs_the_models():
    from traversability.report.ceilings import limited_by

    # no ceiling interval: the model's reaching within AT_THE_CEILING of the ceiling is untold
    assert limited_by(0.99, 0.90, 100, None, 0.975).startswith("the model, within what the map's runs can tell:")
    assert limited_by(0.99, 0.90, 100, None, 0.95) == "the model"
    assert limited_by(0.80, 0.60, 100, 0.75, 0.78).startswith("both, within what the map's runs can tell:")
    assert limited_by(0.80, 0.60, 100, 0.75, 0.70) == "both: low ceiling, and the model below it"
    assert limited_by(0.99, 0.98, 100, None, 0.99).startswith("the simulator")


def test_a_config_without_a_map_to_analyse_gives_an_empty_analysis():
    predictions = pd.DataFrame(
        {"split": "val", "map": "bars1", "texture": "none", "spawn": "random", "run": 0, "t": [1.0]}
        | {"label": [1], "probability": [0.7], "patch_index": [0]}
    )
    rows = error_analysis.rows_to_describe(predictions, {"test": pd.DataFrame()}, {})
    described = error_analysis.describe(rows, Store({}), BEHIND, RESOLUTION)
    result = error_analysis.analyse(described, {}, None, predictions)
    assert result["summary"]["maps"] == [] and not len(result["bins"]) and not len(result["poses"])
