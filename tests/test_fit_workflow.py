"""The fit's rules: opt-in (the default DAG has no fit job), the round x candidate DAG, and a
tiny real fit on a synthetic map and log (slow) that resumes from its files and ends a bad log
with one line naming the file and the row."""

import pandas as pd
import pytest
import yaml
from conftest import copy_workflow, planned_jobs, snakemake, synthetic_fit

from traversability.io import read_json

TARGET = "results/fit/pioneer/summary.json"


def test_the_default_run_has_no_fit_job(tmp_path):
    workdir = copy_workflow(tmp_path)
    jobs = planned_jobs(snakemake(workdir, "-n", "results/report.html", "--configfile", "configs/tiny.yaml").stdout)
    assert jobs and not [rule for rule in jobs if rule.startswith("fit_")]


def test_the_fit_dag_is_rounds_of_parallel_candidates(tmp_path):
    workdir = copy_workflow(tmp_path)
    configfile = synthetic_fit(workdir, rounds=3, population=4)
    jobs = planned_jobs(snakemake(workdir, "-n", TARGET, "--configfile", configfile).stdout)
    assert jobs == {
        "terrain": 2,
        "fit_reference": 2,
        "fit_propose": 3,
        "fit_candidate": 12,
        "fit_finish": 1,
        "fit_evaluate": 4,
        "fit_summary": 1,
    }
    # round 1's proposal waits for every candidate of round 0, and no more
    dag = snakemake(workdir, "-n", "-p", "results/fit/pioneer/round1/state.pkl", "--configfile", configfile).stdout
    assert planned_jobs(dag)["fit_candidate"] == 4


@pytest.mark.slow
def test_a_tiny_fit_runs_resumes_and_rejects_a_bad_log(tmp_path):
    workdir = copy_workflow(tmp_path)
    configfile = synthetic_fit(workdir)
    snakemake(workdir, "-j2", TARGET, "--configfile", configfile)
    summary = read_json(workdir / TARGET)
    assert set(summary["agreement"]["after"]) == {"fit", "held_out", "all"}
    assert summary["maps"]["a"]["fit"] and not summary["maps"]["b"]["fit"]
    assert set(summary["best"]["values"]) == {"friction", "lateral_friction", "wheel_force", "speed", "mass"}
    fitted = yaml.safe_load((workdir / "results/fit/pioneer/robot.yaml").read_text())["robots"]["pioneer_fitted"]
    assert fitted["kind"] == "generated_wheeled" and fitted["speed"] == pytest.approx(
        summary["best"]["values"]["speed"], rel=1e-3
    )
    # the fitted robot as a second config file: a run of both robots, as the README says
    plan = snakemake(
        workdir, "-n", "results/report.html", "--configfile", configfile, "results/fit/pioneer/robot.yaml"
    ).stdout
    assert planned_jobs(plan)["calibrate"] == 2 and "results/pioneer_fitted/calibration.json" in plan
    # resumable: a fit cut short after a candidate of its last round was lost goes on from
    # the files (no proposal, no other candidate again), and the same seed gives the same file
    fits = workdir / "results/fit/pioneer"
    lost = fits / "round1/candidate1.json"
    before = lost.read_text()
    for path in [lost, fits / "fit.json", fits / "robot.yaml", fits / "summary.json", *fits.glob("after/*")]:
        path.unlink()
    jobs = planned_jobs(snakemake(workdir, "-n", TARGET, "--configfile", configfile).stdout)
    assert jobs == {"fit_candidate": 1, "fit_finish": 1, "fit_evaluate": 2, "fit_summary": 1}
    snakemake(workdir, "-j2", TARGET, "--configfile", configfile)
    assert lost.read_text() == before
    assert read_json(workdir / TARGET)["best"] == summary["best"]
    # a log whose time goes back: the job ends with one line naming the file and the row
    frame = pd.read_csv(workdir / "runs.csv")
    frame.loc[30, "t"] = 0.0
    frame.to_csv(workdir / "runs.csv", index=False)
    result = snakemake(workdir, "-j1", TARGET, "--configfile", configfile, check=False)
    assert result.returncode != 0
    assert "runs.csv: line 32: t = 0 s goes back in time (run 0" in result.stdout + result.stderr
