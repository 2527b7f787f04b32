import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
WORKFLOW_FILES = ["Snakefile", "rules", "scripts", "schemas", "configs", "config.yaml", "envs", "profiles"]
# the small model of the trav predict / plan tests: smaller than the thesis's 78 px patch so
# that it trains in seconds, 15 px behind the pose sensor and 25 px ahead (40 px at 2 cm/px)
SMALL_PATCH = {"behind": 0.3, "ahead": 0.5, "resolution": 0.02, "size": 40, "threshold": 0.2}
SMALL_META = {"architecture": "microresnet-7x7-se", "task": "classification", "patch": SMALL_PATCH}


@pytest.fixture(scope="session")
def untrained_model(tmp_path_factory):
    """A checkpoint of an untrained MicroResNet-7x7-SE on the SMALL_META patch."""
    import torch

    from traversability.inference import save_checkpoint
    from traversability.models import build_model

    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("model") / "untrained.pt"
    save_checkpoint(path, build_model(SMALL_META["architecture"], SMALL_META["task"], SMALL_PATCH["size"]), SMALL_META)
    return path


def copy_workflow(target: Path) -> Path:
    """A copy of the workflow (not of results/) in which Snakemake can run on its own."""
    for name in WORKFLOW_FILES:
        source = ROOT / name
        if source.is_dir():
            shutil.copytree(source, target / name)
        else:
            shutil.copy(source, target / name)
    return target


def snakemake(workdir: Path, *args, check=True, env=None):
    """Run the snakemake of this interpreter's environment in ``workdir`` (``env``: variables
    added to this process's environment)."""
    command = [sys.executable, "-m", "snakemake", *args]
    result = subprocess.run(
        command, cwd=workdir, capture_output=True, text=True, env={**os.environ, **env} if env else None
    )
    if check and result.returncode != 0:
        raise AssertionError(f"{' '.join(command)} failed:\n{result.stdout[-4000:]}\n{result.stderr[-4000:]}")
    return result


def planned_jobs(output: str) -> dict[str, int]:
    """Job counts per rule from the 'Job stats' table of a dry run."""
    jobs, inside = {}, False
    for line in output.splitlines():
        if line.startswith("Job stats"):
            inside = True
            continue
        if inside:
            parts = line.split()
            if len(parts) == 2 and parts[1].isdigit() and parts[0] != "total":
                jobs[parts[0]] = int(parts[1])
            elif parts and parts[0] == "total":
                break
    return jobs


# the folder, in the tiny run's workflow copy, where each of its jobs lists the files it opened
AUDIT = "audit"


@pytest.fixture(scope="session")
def finished(tmp_path_factory):
    """A workflow copy where the tiny config ran to the report from scratch, every job under
    the file audit of traversability.workflow.run_script: the reference run of the workflow
    tests, and the one that never stopped for the fault tests (whose killed run must end with
    its files)."""
    from traversability.workflow import AUDIT_ENV

    workdir = copy_workflow(tmp_path_factory.mktemp("workflow"))
    snakemake(
        workdir,
        "-j2",
        "results/report.html",
        "--configfile",
        "configs/tiny.yaml",
        env={AUDIT_ENV: str(workdir / AUDIT)},
    )
    return workdir


def copy_without(finished: Path, target: Path, tuples=(), robot: str = "krock") -> Path:
    """A copy of the ``finished`` run at ``target`` (modification times and Snakemake's records
    kept) without ``tuples``' files from their simulation to their labels. The chain goes whole:
    Snakemake leaves a missing file missing while the files after it are on disk."""
    shutil.copytree(finished, target, symlinks=True)  # copy2: modification times kept
    for name in tuples:
        for folder in ("runs", "parsed", "patches", "labels"):
            for gone in (target / "results" / robot / folder).glob(f"{name}.*"):
                gone.unlink()
    return target


@pytest.fixture
def flat_map():
    return np.zeros((200, 200), dtype=np.float32)


def synthetic_fit(workdir, rounds=2, population=2):
    """configs/pioneer_fit.yaml on two small synthetic maps (a .npy of gentle bumps) with two
    recorded runs each, driving straight at 0.08 m/s: fit on one map, the other held out."""
    config = yaml.safe_load((workdir / "configs" / "pioneer_fit.yaml").read_text())
    rng = np.random.default_rng(0)
    np.save(workdir / "bumps.npy", (0.03 * rng.random((150, 150))).astype(np.float32))
    t = np.arange(150) / 50.0
    runs = []
    for run, (y, yaw) in enumerate([(-0.8, 0.0), (0.8, np.pi)]):
        x0 = -1.0 if yaw == 0 else 1.0
        x = x0 + 0.08 * t * np.cos(yaw)
        runs.append(pd.DataFrame({"run": run, "t": t, "x": x, "y": y, "z": 0.0, "roll": 0, "pitch": 0, "yaw": yaw}))
    pd.concat(runs).to_csv(workdir / "runs.csv", index=False)
    base = {"kind": "file", "path": "bumps.npy", "height": 1.0, "runs": 2, "max_time": 3.0, "size": 3.0}
    config["maps"] = {"a": {**base, "role": "train"}, "b": {**base, "role": "test"}}
    config["threshold_calibration"] = {"obstacle": "a", "slope": "b"}
    config["travmap"] = {"maps": ["b"]}
    reference = config["reference_runs"]["pioneer"]
    reference["runs"] = {"a": {"poses": "runs.csv"}, "b": {"poses": "runs.csv"}}
    reference["label"] = {"t_min": 0.2, "t_max": 1.5}
    reference["fit"].update(
        maps=["a"], rounds=rounds, population=population, runs_per_map=1, max_time=3.0, evaluation_runs=None
    )
    (workdir / "fit.yaml").write_text(yaml.safe_dump(config))
    return "fit.yaml"
