"""Model selection and the thesis's tables 5.1, 5.3 and 5.4 from hand-made metric files."""

import math

import pytest

from traversability.io import read_json, write_json
from traversability.report import selection_tables
from traversability.selection import model_table, select_best


def _metrics(path, parameters, val, test, evaluation, mse=None):
    """A metrics file as evaluate_splits writes it: (accuracy, roc_auc) per split."""
    splits = {"val": val, "test": test, "evaluation": evaluation}
    data = {"model": {"parameters": parameters, "epoch": 3}}
    for name, (accuracy, auc) in splits.items():
        data[name] = {"accuracy": accuracy, "roc_auc": auc, "samples": 100}
        if mse is not None:
            data[name]["mse"] = mse[name]
    write_json(data, path)
    return str(path)


def _model_files(metric_files, root):
    """A stand-in model file per metrics file (its bytes: its own name), under root/models."""
    models = []
    for f in metric_files:
        model = root / "models" / f.split("metrics/")[1].replace(".json", ".pt")
        model.parent.mkdir(parents=True, exist_ok=True)
        model.write_bytes(model.name.encode())
        models.append(str(model))
    return models


@pytest.fixture
def metric_files(tmp_path):
    sel, final = tmp_path / "metrics" / "selection", tmp_path / "metrics" / "final"
    mse = {"val": 0.01, "test": 0.02, "evaluation": 0.04}
    return [
        _metrics(final / "microresnet-7x7-se-classification-0.json", 314282, (0.9, 0.95), (0.88, 0.93), (0.7, 0.75)),
        _metrics(sel / "microresnet-7x7-se-classification-0.json", 314282, (0.85, 0.90), (0.80, 0.86), (0.6, 0.7)),
        _metrics(sel / "microresnet-7x7-se-classification-1.json", 314282, (0.86, 0.92), (0.84, 0.90), (0.6, 0.6)),
        _metrics(sel / "original-classification-0.json", 974351, (0.70, math.nan), (0.7, 0.80), (0.5, 0.5)),
        _metrics(sel / "microresnet-7x7-se-regression-0.json", 314282, (0.80, 0.88), (0.78, 0.85), (0.6, 0.65), mse),
        _metrics(
            sel / "microresnet-7x7-se-regression-1.json",
            314282,
            (0.82, 0.90),
            (0.80, 0.87),
            (0.6, 0.67),
            {k: 2 * v for k, v in mse.items()},
        ),
    ]


def test_model_table_reads_architecture_task_and_seed_from_the_file_name(metric_files):
    table = model_table(metric_files)
    row = table[table["model"] == "selection/microresnet-7x7-se-regression-1"].iloc[0]
    assert (row["architecture"], row["task"], row["seed"], row["stage"]) == (
        "microresnet-7x7-se",
        "regression",
        1,
        "selection",
    )
    assert row["val_mse"] == pytest.approx(0.02)
    assert math.isnan(table[table["architecture"] == "original"].iloc[0]["val_mse"])  # a classifier has no MSE


def test_the_best_validation_auc_wins_and_an_undefined_auc_ranks_last(metric_files, tmp_path):
    classifiers = [f for f in metric_files if "classification" in f]
    models = _model_files(classifiers, tmp_path)
    result = select_best(classifiers, models, tmp_path / "best.pt", tmp_path / "best.json")
    assert result["best"] == "final/microresnet-7x7-se-classification-0"  # val AUC 0.95
    assert (tmp_path / "best.pt").read_bytes() == b"microresnet-7x7-se-classification-0.pt"
    assert "final" in result["source"]
    ranking = [r["model"] for r in read_json(tmp_path / "best.json")["ranking"]]
    assert ranking == [
        "final/microresnet-7x7-se-classification-0",
        "selection/microresnet-7x7-se-classification-1",
        "selection/microresnet-7x7-se-classification-0",
        "selection/original-classification-0",
    ]


def test_with_validation_maps_their_mean_auc_ranks_the_models_not_the_pooled_split(tmp_path):
    import pandas as pd

    from traversability.errors import InputError
    from traversability.selection import selection_score, validation_score

    def metrics(name, pooled, ridges, hills):
        path = tmp_path / "metrics" / "final" / f"{name}-classification-0.json"
        maps = {"bars1": {"roc_auc": 0.8}, "ridges": {"roc_auc": ridges}, "hills": {"roc_auc": hills}}
        write_json({"model": {"parameters": 10, "epoch": 1}, "val": {"roc_auc": pooled, "maps": maps}}, path)
        return str(path)

    files = [metrics("edges", 0.90, 0.89, 0.90), metrics("random", 0.88, 0.93, 0.92)]
    models = _model_files(files, tmp_path)
    assert select_best(files, models, tmp_path / "a.pt", tmp_path / "a.json")["best"] == "final/edges-classification-0"
    result = select_best(files, models, tmp_path / "b.pt", tmp_path / "b.json", ["ridges", "hills"])
    assert result["best"] == "final/random-classification-0"
    assert result["score"] == pytest.approx(0.925) and result["validation_maps"] == ["hills", "ridges"]
    assert "hills, ridges" in result["criterion"]
    with pytest.raises(InputError, match="edges-classification-0.json: validation maps quarry"):
        select_best(files, models, tmp_path / "c.pt", tmp_path / "c.json", ["quarry"])
    # a map of one label ranks no model: the others rank them; none left, no score
    assert selection_score({"maps": {"a": {"roc_auc": None}, "b": {"roc_auc": 0.8}}}, ["a", "b"]) == 0.8
    assert math.isnan(selection_score({"maps": {"ridges": {"roc_auc": None}}}, ["ridges"]))
    # maps of one label for every candidate (a robot that crosses all of them) rank nothing:
    # the whole val split ranks the candidates, and best.json says so
    flat = [metrics("flat", 0.8, None, None), metrics("steep", 0.9, None, None)]
    result = select_best(flat, _model_files(flat, tmp_path), tmp_path / "d.pt", tmp_path / "d.json", ["ridges"])
    assert result["best"] == "final/steep-classification-0" and result["validation_maps"] == []
    assert result["criterion"] == "validation ROC AUC (the validation maps ridges hold one label only)"
    # a val table's score, as benchmarks/score_models.py ranks saved models
    val = pd.DataFrame({"map": ["a", "a", "r", "r", "r"], "label": [0, 1, 0, 1, 1]})
    scores = [0.9, 0.1, 0.2, 0.6, 0.7]
    assert validation_score(val, scores) == pytest.approx(2 / 6)  # pooled: map a ranks backwards
    assert validation_score(val, scores, ["r"]) == pytest.approx(1.0)


def test_table_5_1_has_mean_and_top_per_architecture_and_the_baselines(metric_files, tmp_path):
    baseline = tmp_path / "baseline.json"
    write_json(
        {"model": {"architecture": "hog_rf"}, "val": {"roc_auc": 0.8}, "test": {"roc_auc": 0.78, "accuracy": 0.7}},
        baseline,
    )
    table = selection_tables(metric_files, [str(baseline)])["5.1"].set_index("model")
    se = table.loc["microresnet-7x7-se"]
    assert se["seeds"] == 2 and se["parameters"] == 314282
    assert se["test ROC AUC (mean)"] == pytest.approx(0.88)
    assert se["test ROC AUC (top)"] == pytest.approx(0.90)
    assert se["val ROC AUC (mean)"] == pytest.approx(0.91)
    assert table.loc["baseline: hog_rf", "test ROC AUC (mean)"] == pytest.approx(0.78)
    assert table.loc[
        "final: microresnet-7x7-se (full training budget, one seed)", "test ROC AUC (top)"
    ] == pytest.approx(0.93)
    assert "microresnet-7x7-se" in table.index and not any("regression" in m for m in table.index)


def test_tables_5_3_and_5_4_compare_regression_with_the_classifier(metric_files):
    tables = selection_tables(metric_files, [])
    mse = tables["5.3"].set_index("model").loc["microresnet-7x7-se"]
    assert mse["val MSE (cm²)"] == pytest.approx(150.0)  # mean of 0.01 and 0.02 m², in cm²
    assert mse["evaluation MSE (cm²)"] == pytest.approx(600.0)
    assert list(tables["5.3"]["model"]) == ["microresnet-7x7-se"]  # the original CNN has no regression run here
    test = tables["5.4"].set_index(["model", "set"]).loc[("microresnet-7x7-se", "test")]
    assert test["regression thresholded accuracy"] == pytest.approx(0.79)
    assert test["classifier accuracy"] == pytest.approx(0.82)  # the selection classifiers only, not the final
    assert test["regression ROC AUC"] == pytest.approx(0.86)


def test_figure_5_1_plots_the_regressor_with_the_lowest_validation_mse(metric_files, tmp_path):
    import numpy as np
    import pandas as pd

    from traversability.report import regression_figure

    rng = np.random.default_rng(0)
    real = rng.uniform(-0.1, 0.5, 300)
    table = pd.DataFrame(
        {
            "advancement": real,
            "probability": real + rng.normal(0, 0.05, 300),
            "label": real > 0.2,
            "split": np.repeat(["val", "test", "evaluation"], 100),
        }
    )
    best = tmp_path / "metrics" / "selection" / "microresnet-7x7-se-regression-0.predictions.parquet"
    table.to_parquet(best)
    figure = regression_figure(metric_files, [str(best)], 0.2)
    titles = [ax.get_title() for ax in figure.axes]
    assert len(titles) == 2 and titles[0].startswith("real test") and titles[1].startswith("synthetic evaluation")
    assert "regression-0" in figure._suptitle.get_text()
    other = str(best).replace("-0.predictions", "-1.predictions")  # the seed with the higher MSE only
    assert regression_figure(metric_files, [other], 0.2) is None
    classifiers = [f for f in metric_files if "classification" in f]
    assert regression_figure(classifiers, [str(best)], 0.2) is None


def test_an_ensemble_competes_on_validation_and_its_members_and_spread_are_shown(metric_files, tmp_path):
    final = tmp_path / "metrics" / "final"
    seed1 = _metrics(final / "microresnet-7x7-se-classification-1.json", 314282, (0.9, 0.94), (0.88, 0.89), (0.7, 0.7))
    ensemble = final / "ensemble-classification-0.json"
    _metrics(ensemble, 628564, (0.91, 0.96), (0.89, 0.94), (0.7, 0.76))
    data = read_json(ensemble)
    members = ["final/microresnet-7x7-se-classification-0", "final/microresnet-7x7-se-classification-1"]
    data["model"].update(architecture="ensemble", members=[{"model": m} for m in members], mirror=True)
    write_json(data, ensemble)
    files = [metric_files[0], seed1, *metric_files[1:], str(ensemble)]
    classifiers = [f for f in files if "classification" in f]
    models = _model_files(classifiers, tmp_path)
    result = select_best(classifiers, models, tmp_path / "best.pt", tmp_path / "best.json")
    assert result["best"] == "final/ensemble-classification-0" and result["members"] == members
    table = selection_tables(files, [])["5.1"].set_index("model")
    seeds = table.loc["final: microresnet-7x7-se (full training budget, 2 seeds)"]
    assert seeds["seeds"] == 2
    assert (seeds["test ROC AUC (low)"], seeds["test ROC AUC (top)"]) == pytest.approx((0.89, 0.93))
    assert table.loc[
        "final: averaged over its seeds and mirror (mean probability)", "test ROC AUC (mean)"
    ] == pytest.approx(0.94)
    # a single model's selection names no members
    assert "members" not in select_best(classifiers[:2], models[:2], tmp_path / "b.pt", tmp_path / "b.json")


def test_the_report_names_the_criterion_that_ranked_the_models(metric_files):
    from traversability.report.models import selection_section

    best = "final/microresnet-7x7-se-classification-0"
    assert "best <b>validation ROC AUC</b>" in "".join(selection_section(metric_files, [], [], best, 0.2))
    selection = {
        "criterion": "mean ROC AUC of the validation maps (ridges)",
        "validation_maps": ["ridges"],
        "ranking": [{"model": best, "selection_score": 0.931}, {"model": "selection/x", "selection_score": None}],
    }
    text = "".join(selection_section(metric_files, [], [], best, 0.2, selection=selection))
    assert "best <b>mean ROC AUC of the validation maps (ridges)</b> is kept" in text
    assert f"Ranked by it: {best} 0.931." in text
