import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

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


@pytest.fixture
def flat_map():
    return np.zeros((200, 200), dtype=np.float32)
