"""The whole DAG on the tiny config through Snakemake, and the plans of incremental reruns."""

import json
import re
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pytest
import yaml
from conftest import AUDIT, copy_workflow, planned_jobs, snakemake

from traversability.io import read_json
from traversability.training import resume_path

pytestmark = pytest.mark.slow
TARGET = "results/report.html"


def edited(workdir, edit, name="edited.yaml"):
    config = yaml.safe_load((workdir / "configs" / "tiny.yaml").read_text())
    edit(config)
    (workdir / name).write_text(yaml.safe_dump(config))
    return name


def plan(workdir, configfile):
    result = snakemake(workdir, "-n", TARGET, "--configfile", configfile)
    return planned_jobs(result.stdout + result.stderr), result.stdout + result.stderr


def test_tiny_run_produces_the_report(finished):
    report = (finished / TARGET).read_text()
    for section in (
        "Summary",
        "Terrains",
        "Simulation and dataset per map",
        "Robot calibration and patch geometry",
        "Training of the best model",
        "Model selection",
        "Metrics of the best model",
        "Traversability maps",
        "How repeatable are the labels?",
        "Every held-out map against its ceiling",
        "Where the estimator is wrong",
        "<h3>quarry (real test, kind dem)</h3>",
        "Throughput",
        "Time and memory per rule",
    ):
        assert section in report, section
    assert len(re.findall(r'<img alt="[^"]*" src="data:image/png;base64,', report)) >= 5
    histories = sorted((finished / "results" / "krock" / "models").glob("*/*.history.csv"))
    assert len(histories) == 5  # the two seeds of the final model and the tiny selection matrix
    for path in histories:
        history = pd.read_csv(path)
        epochs = 2 if path.parent.name == "final" else 1
        assert len(history) == epochs and history["train_loss"].notna().all(), path
    assert (finished / "results" / "krock" / "models" / "best.pt").is_file()
    ranking = [r["model"] for r in read_json(finished / "results" / "krock" / "models" / "best.json")["ranking"]]
    assert "final/ensemble-classification-0" in ranking and len(ranking) == 5  # the ensemble competes
    ensemble = read_json(finished / "results" / "krock" / "metrics" / "final" / "ensemble-classification-0.json")[
        "model"
    ]
    assert [m["model"] for m in ensemble["members"]] == [
        "final/microresnet-7x7-se-classification-0",
        "final/microresnet-7x7-se-classification-1",
    ]
    assert ensemble["mirror"] is True
    for baseline in ("majority", "hog_rf"):
        assert (finished / "results" / "krock" / "baselines" / f"{baseline}.json").is_file()
    runs = pd.concat(pd.read_parquet(p) for p in (finished / "results" / "krock" / "runs").glob("*.runs.parquet"))
    assert set(runs["status"]) <= {"ok", "failed"}
    for rule in ("terrain", "simulate", "crop", "train", "report"):
        assert list((finished / "results" / "benchmarks" / rule).rglob("*.tsv")), rule
    errors = read_json(finished / "results" / "krock" / "errors" / "summary.json")
    # tiny.yaml's test map, and its real map kept for validation, which also ranks the models
    assert sorted((m["map"], m["split"]) for m in errors["maps"]) == [("quarry", "test"), ("ridges", "val")]
    selection = read_json(finished / "results" / "krock" / "models" / "best.json")
    assert selection["validation_maps"] == ["ridges"] and "ridges" in selection["criterion"]
    val = pd.read_parquet(finished / "results" / "krock" / "dataset" / "val.parquet")
    train = pd.read_parquet(finished / "results" / "krock" / "dataset" / "train.parquet")
    assert "ridges" in set(val["map"]) and "ridges" not in set(train["map"])
    assert {c["descriptor"] for c in errors["maps"][0]["concentration"]} == {
        "slope_deg",
        "roughness_m",
        "step_m",
        "heading_deg",
    }


def undeclared_reads(record: dict) -> list[str]:
    """The files of the workflow copy that a job opened for reading and its rule does not declare:
    all but its inputs, its outputs and the temporaries beside them (atomic writes, the training's
    resume file), its log, and Snakemake's and the audit's own folders. Reads of forked workers
    (the repeatability walks) count as the job's."""
    cwd = Path(record["cwd"])
    inputs = {(cwd / f).resolve() for f in record["input"]}
    logs = {(cwd / f).resolve() for f in record["log"]}
    outputs = [(cwd / f).resolve() for f in record["output"]]
    undeclared = []
    for name in record["opened"]:
        path = Path(name).resolve()
        if not path.is_relative_to(cwd) or path in inputs or path in logs:
            continue
        if path.relative_to(cwd).parts[0] in (".snakemake", AUDIT):
            continue
        written = [*outputs, *(resume_path(out) for out in outputs)]  # training's resume file, beside its model
        if path in written or any(path.parent == w.parent and path.name.startswith(f".{w.name}.") for w in written):
            continue  # or the temporary of an atomic write of one of them (io.atomic_path), renamed to it

        undeclared.append(str(path.relative_to(cwd)))
    return undeclared


def test_every_file_a_job_opens_is_an_input_of_its_rule(finished):
    records = [json.loads(f.read_text()) for f in sorted((finished / AUDIT).glob("*.json"))]
    rules = {r["rule"] for r in records}
    assert {
        "terrain",
        "simulate",
        "crop",
        "merge",
        "train",
        "evaluate",
        "baseline",
        "interpret",
        "repeatability",
        "error_analysis",
        "report",
    } <= rules, rules
    failures = {f"{r['rule']} {r['wildcards']}": bad for r in records if (bad := undeclared_reads(r))}
    assert not failures, failures
    # the audit sees the reads that matter: training opens the patch files through the split tables
    for record in records:
        if record["rule"] == "train":
            opened = {Path(f).name for f in record["opened"]}
            assert {Path(f).name for f in record["input"] if f.endswith(".npy")} & opened, record["wildcards"]
    simulate = next(r for r in records if r["rule"] == "simulate")
    assert any(f.endswith(".urdf") for f in simulate["opened"])  # pybullet's read, announced


def test_no_op_rerun_plans_nothing(finished):
    result = snakemake(finished, "-n", TARGET, "--configfile", "configs/tiny.yaml")
    assert "Nothing to be done" in result.stdout + result.stderr


def test_editing_one_map_reruns_only_that_map_onward(finished):
    name = edited(finished, lambda c: c["maps"]["bars1"]["params"].update(feature_size=1.2))
    jobs, output = plan(finished, name)
    assert jobs.get("terrain") == 1 and jobs.get("simulate") == 1, jobs
    assert "results/krock/runs/bars1-none-random.parquet" in output
    assert "results/krock/runs/bumps1-none-random.parquet" not in output
    for rule in ("merge", "select", "report"):
        assert jobs.get(rule) == 1, (rule, jobs)
    assert jobs.get("train") == 5 and jobs.get("evaluate") == 6 and jobs.get("baseline") == 2, jobs


def test_changing_the_threshold_reruns_label_onward_and_no_simulation(finished):
    name = edited(finished, lambda c: c["dataset"].update(threshold=0.25))
    jobs, _ = plan(finished, name)
    assert "simulate" not in jobs and "parse" not in jobs and "crop" not in jobs, jobs
    assert jobs.get("label") == 5 and jobs.get("merge") == 1 and jobs.get("train") == 5, jobs


def test_changing_the_time_window_reruns_parse_onward(finished):
    name = edited(finished, lambda c: c["dataset"].update(dt=1.5))
    jobs, _ = plan(finished, name)
    assert "simulate" not in jobs and jobs.get("parse") == 5, jobs


def test_changing_a_training_setting_reruns_training_onward(finished):
    name = edited(finished, lambda c: c["training"].update(learning_rate=0.002))
    jobs, _ = plan(finished, name)
    # the fresh walks of rule repeatability do not depend on the model: the report joins its scores
    assert set(jobs) == {
        "train",
        "ensemble",
        "evaluate",
        "select",
        "travmap",
        "interpret",
        "robustness",
        "error_analysis",
        "report",
    }, jobs


def test_changing_the_ensemble_reruns_it_and_no_training(finished):
    name = edited(finished, lambda c: c["ensemble"].update(mirror=False))
    jobs, output = plan(finished, name)
    assert "train" not in jobs and jobs.get("ensemble") == 1 and jobs.get("evaluate") == 1, jobs
    assert "results/krock/metrics/final/ensemble-classification-0.json" in output


def test_the_robustness_rule_sees_the_whole_study_defaults_included(finished):
    from traversability.study import DEFAULT_STUDY

    # tiny.yaml sets robustness.runs: 1; spelling out a default of the study changes nothing
    same = edited(finished, lambda c: c["robustness"].update(seed=DEFAULT_STUDY["seed"]), "same_study.yaml")
    jobs, _ = plan(finished, same)
    assert not jobs, jobs
    # one default of the study differing reruns the study and the report only
    other = edited(
        finished, lambda c: c["robustness"].update(drop_first=DEFAULT_STUDY["drop_first"] + 0.5), "other_study.yaml"
    )
    jobs, _ = plan(finished, other)
    assert set(jobs) == {"robustness_walks", "robustness", "report"}, jobs


# -- several robots in one DAG ----------------------------------------------------------------


def with_robots(workdir, robots, name):
    """The tiny config with ``robots`` (the new key) in place of its single robot: key."""
    return edited(workdir, lambda c: (c.pop("robot"), c.update(robots=robots)), name)


TWO = {"krock": {"kind": "generated_legged"}, "pioneer": {"kind": "generated_wheeled"}}


def planned_outputs(output: str) -> list[str]:
    """The output files of every job of a dry run."""
    return [
        path.strip()
        for line in output.splitlines()
        if line.strip().startswith("output:")
        for path in line.split("output:", 1)[1].split(",")
    ]


@pytest.fixture(scope="module")
def two_robots(finished, tmp_path_factory):
    """(workdir, plan of adding a wheeled robot to the finished tiny run, its jobs' outputs): a
    copy of the finished run that then ran the two-robot config to the report."""
    workdir = tmp_path_factory.mktemp("two") / "workflow"
    shutil.copytree(finished, workdir, symlinks=True)  # copy2: modification times kept
    name = with_robots(workdir, TWO, "two.yaml")
    jobs, output = plan(workdir, name)
    snakemake(workdir, "-j2", TARGET, "--configfile", name)
    return workdir, jobs, planned_outputs(output)


def test_adding_a_robot_plans_only_its_jobs(two_robots):
    _, jobs, outputs = two_robots
    # maps, textures and spawns are shared: the new robot drives on the same ones
    assert not {"terrain", "texture", "spawns"} & set(jobs), jobs
    assert jobs.get("robot") == 1 and jobs.get("calibrate") == 1 and jobs.get("threshold") == 1, jobs
    assert jobs.get("simulate") == 5 and jobs.get("label") == 5 and jobs.get("merge") == 1, jobs
    assert jobs.get("train") == 5 and jobs.get("ensemble") == 1 and jobs.get("select") == 1, jobs
    assert outputs and not [path for path in outputs if path.startswith("results/krock/")], outputs
    assert "results/pioneer/runs/bars1-none-random.parquet" in outputs


def test_the_report_has_a_card_per_robot_and_compares_them(two_robots):
    workdir, _, _ = two_robots
    report = (workdir / TARGET).read_text()
    for section in ("Robots", "Robots compared", "Model selection"):
        assert f">{section}</h2>" in report, section
    for name in TWO:
        assert f'<img alt="robot {name}"' in report
        card = json.loads((workdir / "results" / name / "card.json").read_text())
        assert card["speed"] > 0.1 and card["highest_step"] >= 0.02 and card["real_time_factor"] > 1
    pioneer = json.loads((workdir / "results" / "pioneer" / "card.json").read_text())
    assert pioneer["highest_step"] == 0.05 and pioneer["threshold"] == pytest.approx(0.096, abs=0.005)
    assert '<img alt="traversability of bars1 per robot"' in report  # tiny.yaml draws bars1 only


def test_editing_one_robot_reruns_only_its_jobs(two_robots):
    workdir, _, _ = two_robots
    faster = {**TWO, "pioneer": {"kind": "generated_wheeled", "speed": 0.2}}
    jobs, output = plan(workdir, with_robots(workdir, faster, "faster.yaml"))
    outputs = planned_outputs(output)
    assert jobs.get("simulate") == 5 and jobs.get("calibrate") == 1 and "terrain" not in jobs, jobs
    assert not [path for path in outputs if path.startswith("results/krock/")], outputs
    slower = {**TWO, "krock": {"kind": "generated_legged", "gait": {"frequency": 0.9}}}
    jobs, output = plan(workdir, with_robots(workdir, slower, "slower.yaml"))
    outputs = planned_outputs(output)
    assert jobs.get("simulate") == 5 and jobs.get("calibrate") == 1, jobs
    assert not [path for path in outputs if path.startswith("results/pioneer/")], outputs
    # the label threshold of one robot reruns its labels onward, no simulation
    stricter = {**TWO, "pioneer": {"kind": "generated_wheeled", "threshold": 0.12}}
    jobs, output = plan(workdir, with_robots(workdir, stricter, "stricter.yaml"))
    assert "simulate" not in jobs and jobs.get("label") == 5 and jobs.get("merge") == 1, jobs
    assert not [path for path in planned_outputs(output) if path.startswith("results/krock/")]


def test_lint_is_clean(finished):
    result = snakemake(finished, "--lint", "--configfile", "configs/tiny.yaml", check=False)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Lints for" not in result.stdout + result.stderr


@pytest.mark.parametrize("profile", ["profiles/local", "profiles/slurm"])
def test_profiles_build_the_dag(tmp_path, profile):
    workdir = copy_workflow(tmp_path)
    result = snakemake(workdir, "-n", "--profile", profile, TARGET, "--configfile", "configs/tiny.yaml")
    assert "report" in planned_jobs(result.stdout + result.stderr)


CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed (.ci/run installs it)")
def test_report_renders_in_a_real_browser(finished, tmp_path):
    flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--enable-logging=stderr",
        "--v=0",
        "--virtual-time-budget=5000",
    ]
    url = (finished / TARGET).as_uri()
    dom = subprocess.run([CHROMIUM, *flags, "--dump-dom", url], capture_output=True, text=True, timeout=120)
    images = re.search(r'data-images="(\d+)"', dom.stdout)
    broken = re.search(r'data-broken-images="(\d+)"', dom.stdout)
    assert images and broken, dom.stderr[-2000:]
    assert int(images.group(1)) >= 10 and int(broken.group(1)) == 0
    # the report writes nothing to the console when it renders (its own check logs only a
    # broken image); chromium logs every console message and uncaught error as a CONSOLE line
    console = [line for line in dom.stderr.splitlines() if ":CONSOLE" in line]
    assert not console, console[:5]
    shot = tmp_path / "report.png"
    subprocess.run(
        [CHROMIUM, *flags, "--window-size=1200,3000", f"--screenshot={shot}", url],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert shot.stat().st_size > 50_000  # a page with figures, not a blank one


def test_a_new_spawn_count_reruns_that_map_from_its_spawns(finished):
    name = edited(finished, lambda c: c["maps"]["bars1"].update(runs=5))
    jobs, output = plan(finished, name)
    assert "terrain" not in jobs and "texture" not in jobs, jobs
    assert jobs.get("spawns") == 1 and jobs.get("simulate") == 1 and jobs.get("merge") == 1, jobs


def test_a_new_map_adds_only_its_own_jobs_and_merge_onward(finished):
    def add(config):
        config["maps"]["steps9"] = {"kind": "steps", "height": 0.1, "role": "train", "runs": 2, "max_time": 5.0}

    jobs, output = plan(finished, edited(finished, add))
    assert jobs.get("terrain") == 1 and jobs.get("simulate") == 1, jobs
    assert "results/krock/runs/steps9-none-random.parquet" in output
    assert jobs.get("merge") == 1 and jobs.get("report") == 1, jobs


def test_replacing_a_user_heightmap_file_reruns_that_map(finished):
    import numpy as np

    np.save(finished / "user.npy", np.zeros((250, 250), np.float32))

    def add(config):
        config["maps"]["mine"] = {
            "kind": "file",
            "path": "user.npy",
            "height": 1.0,
            "role": "train",
            "runs": 2,
            "max_time": 5.0,
        }

    name = edited(finished, add, "with_file.yaml")
    snakemake(finished, "-j1", "results/maps/mine.npz", "--configfile", name)
    jobs, _ = plan(finished, name)
    assert "terrain" not in jobs, jobs  # built, nothing changed
    np.save(finished / "user.npy", np.full((250, 250), 0.05, np.float32))
    jobs, output = plan(finished, name)
    assert jobs.get("terrain") == 1 and "results/maps/mine.npz" in output, jobs


def test_every_job_log_records_its_start_up_work_and_peak_memory(finished):
    import sys

    logs = [p for p in (finished / "results" / "logs").rglob("*.log") if p.stat().st_size]
    assert len(logs) > 20
    for log in logs:
        text = log.read_text()
        if "start-up" in text:
            assert re.search(r"start-up \d+\.\d+ s", text) and re.search(r"work \d+\.\d+ s", text), log
            peak = re.search(r"peak memory (\d+) MB", text)  # the kernel's: an interpreter and numpy at least
            assert peak and 50 < int(peak[1]) < 4000, log
    script = Path(__file__).resolve().parents[1] / "benchmarks" / "overhead.py"
    run = subprocess.run(
        [sys.executable, str(script), str(finished / "results"), "--wall", "600"], capture_output=True, text=True
    )
    assert run.returncode == 0, run.stderr
    jobs = int(re.search(r"(\d+) jobs: start-up", run.stdout).group(1))
    assert jobs >= 0.9 * len(logs)  # nearly every job runs a script; the robot rule may not
    assert re.search(r"overhead \(start-up \+ outside\) \d+\.\d %", run.stdout)


def test_an_active_round_simulates_where_a_first_model_is_unsure_and_trains_on_it(finished, tmp_path):
    """One active round on the finished tiny run: only the round's jobs and its rows' own
    simulations are planned; its rows reach training, never validation."""
    workdir = tmp_path / "workflow"
    shutil.copytree(finished, workdir, symlinks=True)  # copy2: modification times kept
    name = edited(workdir, lambda c: c.update(active={"rounds": 1, "runs": 2, "epochs": 1, "samples_per_epoch": 256}))
    jobs, _ = plan(workdir, name)
    assert "terrain" not in jobs and "spawns" not in jobs, jobs
    assert jobs.get("round_dataset") == 1 and jobs.get("round_model") == 1, jobs
    assert jobs.get("round_spawns") == 3 and jobs.get("simulate") == 3, jobs  # bumps1 twice (2 textures), bars1
    before = pd.read_parquet(workdir / "results/krock/dataset/val.parquet")
    snakemake(workdir, "-j2", "results/krock/dataset/train.parquet", "--configfile", name)
    spawns = pd.read_parquet(workdir / "results/krock/active/round1/spawns/bars1-none.parquet")
    assert len(spawns) == 2 and (spawns[["x", "y"]].abs() < 2.5).all().all()
    runs = pd.read_parquet(workdir / "results/krock/runs/bars1-none-round1.runs.parquet")
    assert runs[["spawn_x", "spawn_y"]].to_numpy() == pytest.approx(spawns[["x", "y"]].to_numpy())
    train = pd.read_parquet(workdir / "results/krock/dataset/train.parquet")
    val = pd.read_parquet(workdir / "results/krock/dataset/val.parquet")
    assert "round1" in set(train["spawn"]) and "round1" not in set(val["spawn"])
    pd.testing.assert_frame_equal(val, before)


def test_the_roots_of_every_maps_chain_outrank_the_simulations(tmp_path):
    """Snakemake picks among ready jobs by (priority, their inputs' sizes): without a priority
    a terrain job (no inputs) waited until no simulation was ready, and its map's whole chain
    came last. The cheap roots of each map's chain carry rules/common.smk's CHAIN_ROOT_PRIORITY."""
    workdir = copy_workflow(tmp_path)
    output = snakemake(workdir, "-n", TARGET, "--configfile", "configs/tiny.yaml").stdout
    priority = {}
    for block in re.split(r"\n(?=(?:local)?rule \w+:)", output):
        rule = re.match(r"(?:local)?rule (\w+):", block)
        if rule:
            found = re.search(r"^\s+priority: (\d+)", block, re.MULTILINE)
            priority.setdefault(rule.group(1), set()).add(int(found.group(1)) if found else 0)
    for root in ("terrain", "texture", "spawns", "robot", "calibrate"):
        assert priority[root] == {1}, (root, priority[root])
    assert priority["simulate"] == {0} and priority["repeat_map"] == {0}, priority
