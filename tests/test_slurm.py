"""profiles/slurm runs a tuple's chain, the merge and a training on a real SLURM cluster.

The whole DAG to the report is the local workflow tests' (tests/test_workflow.py); under SLURM
every job pays a submission, a Snakemake start-up inside its job and a status poll, so the
report took 9.6 minutes of CI here, and the tiny dataset and a training from scratch 5.4. It starts from
a copy of the tiny run that finished locally (conftest's ``finished``) in which one tuple's
files are gone: its simulate, parse, crop and label jobs (one group job), the merge and one
training (the rule that asks for a GPU where there is one) run under SLURM, and they are what
the profile decides.

Needs a running cluster whose nodes can read this machine's temporary directory: CI starts a
one-node cluster on localhost with ``bash ci/slurm/setup.sh`` (Debian's slurmctld, slurmd,
slurm-client and munge); without one the test is skipped, it installs nothing itself.
"""

import json
import re
import shutil
import subprocess
import sys
import time
from datetime import datetime

import pytest
import torch
from conftest import copy_without, copy_workflow, planned_jobs, synthetic_fit

pytestmark = pytest.mark.slow
TARGETS = ("results/krock/dataset/summary.json", "results/krock/models/selection/original-classification-0.pt")
# the plugin ignores SIGTERM and waits forever on a job SLURM cannot run: SIGINT makes it cancel
# its jobs and stop, SIGKILL follows if that does not help
LIMIT_S = 1200
TUPLE_RULES = ("spawns", "simulate", "parse", "crop", "label")
TUPLE = "quarry-none-random"  # the tuple whose chain runs again under SLURM
NEEDED_CPUS, NEEDED_MEM_MB = 2, 4000  # profile's cores: 2; a group job runs two 2000 MB jobs


@pytest.fixture(scope="session", autouse=True)
def cluster():
    """Skips this module's tests where no cluster is up, before the session's tiny run is made
    for them (a session fixture: set up before the tests' own)."""
    _cluster_or_skip()


def _run(*command, timeout=30):
    return subprocess.run(command, capture_output=True, text=True, timeout=timeout)


def _cluster_or_skip():
    if shutil.which("sinfo") is None or shutil.which("sbatch") is None:
        pytest.skip("SLURM is not installed (CI: bash ci/slurm/setup.sh starts a one-node cluster)")
    try:
        ping = _run("scontrol", "ping")
        nodes = _run("sinfo", "-h", "-N", "-o", "%T %c %m")
    except subprocess.TimeoutExpired:
        pytest.skip("SLURM does not answer (scontrol ping / sinfo timed out)")
    if ping.returncode != 0 or "UP" not in ping.stdout:
        answer = (ping.stdout + ping.stderr).strip().splitlines()
        pytest.skip(
            f"slurmctld is not up (scontrol ping: {answer[0] if answer else ping.returncode}); "
            "CI: bash ci/slurm/setup.sh"
        )
    usable = []
    for line in nodes.stdout.splitlines():
        state, cpus, mem = line.split()
        if state.rstrip("*~#$@").split("+")[0] in ("idle", "mixed", "allocated", "completing"):
            usable.append((int(cpus), int(re.sub(r"\D", "", mem) or 0)))
    if not usable:
        pytest.skip(f"no SLURM node is up (sinfo: {nodes.stdout.strip() or nodes.stderr.strip()})")
    if not any(cpus >= NEEDED_CPUS and mem >= NEEDED_MEM_MB for cpus, mem in usable):
        pytest.skip(f"no SLURM node has {NEEDED_CPUS} CPUs and {NEEDED_MEM_MB} MB (sinfo: {usable})")


def _slurm(workdir, targets, configfile, extra=()):
    """``snakemake --profile profiles/slurm *targets --configfile configfile`` in ``workdir``,
    cut after LIMIT_S; whatever happened, no job of it is left in the queue. Returns
    (output, run_id); fails the test with the output's tail when snakemake failed."""
    command = [
        "timeout",
        "-s",
        "INT",
        "-k",
        "30",
        str(LIMIT_S),
        sys.executable,
        "-m",
        "snakemake",
        "--profile",
        "profiles/slurm",
        *targets,
        "--configfile",
        configfile,
        # poll often, so the DAG's short levels do not wait 20 s each
        "--slurm-init-seconds-before-status-checks",
        "5",
        # keep the logs of successful jobs as the evidence that they ran under SLURM
        "--slurm-keep-successful-logs",
        *extra,
    ]
    start = time.monotonic()
    try:
        result = subprocess.run(command, cwd=workdir, capture_output=True, text=True, timeout=LIMIT_S + 60)
        output = result.stdout + result.stderr
    finally:
        log = "\n".join(p.read_text() for p in (workdir / ".snakemake" / "log").glob("*.log"))
        for run_id in set(re.findall(r"SLURM run ID: (\S+)", log)):
            subprocess.run(["scancel", "--name", run_id], capture_output=True)
    elapsed = time.monotonic() - start
    assert result.returncode == 0, (
        f"snakemake --profile profiles/slurm failed (exit {result.returncode}"
        f"{', timed out' if result.returncode in (124, 137) else ''}) after {elapsed:.0f} s:\n"
        f"{output[-6000:]}"
    )
    return output, re.search(r"SLURM run ID: (\S+)", output).group(1)


def test_slurm_profile_runs_a_tuples_chain_the_merge_and_a_training(finished, tmp_path):
    workdir = copy_without(finished, tmp_path / "workflow", [TUPLE])
    for target in TARGETS:
        (workdir / target).unlink()
    start = time.monotonic()
    output, run_id = _slurm(workdir, TARGETS, "configs/tiny.yaml")
    elapsed = time.monotonic() - start
    summary, model = (workdir / target for target in TARGETS)
    assert json.loads(summary.read_text())["train"]["patches"] > 0, summary.read_text()[:2000]
    assert torch.load(model, map_location="cpu", weights_only=False)["meta"]["architecture"] == "original"
    # the same files as the local run: the cluster changes where jobs run, not what they make
    for same in (f"results/krock/runs/{TUPLE}.parquet", f"results/krock/labels/{TUPLE}.parquet", TARGETS[0]):
        assert (workdir / same).read_bytes() == (finished / same).read_bytes(), same

    # every job went through sbatch, and SLURM ran it
    jobs = planned_jobs(output)
    submitted = re.findall(r"has been submitted with SLURM jobid (\d+)", output)
    assert jobs and submitted, output[-4000:]
    slurm_logs = [p for p in (workdir / ".snakemake" / "slurm_logs").rglob("*.log") if p.is_file()]
    assert {p.stem for p in slurm_logs} >= set(submitted), (sorted(p.stem for p in slurm_logs), submitted)
    seen = _run("squeue", "--states=all", "--noheader", "--name", run_id, "--format=%i|%T")
    states = dict(line.split("|") for line in seen.stdout.split())
    assert "COMPLETED" in states.values(), seen.stdout + seen.stderr  # visible for MinJobAge
    assert not {"PENDING", "RUNNING"} & set(states.values()), states

    # the tuple's chain was grouped: one submission ran its four jobs
    grouped = sum(jobs.get(rule, 0) for rule in TUPLE_RULES)
    assert grouped == 4 and jobs.get("simulate") == 1 and jobs.get("merge") == 1, jobs
    assert list((workdir / ".snakemake" / "slurm_logs").glob("group_tuple*")), "no group job was submitted"
    assert len(submitted) == sum(jobs.values()) - grouped + 1, (len(submitted), jobs)
    print(
        f"SLURM tuple, merge and training: {elapsed:.0f} s, {len(submitted)} submissions for {sum(jobs.values())} jobs"
    )


def test_a_fit_rounds_candidates_run_side_by_side_on_slurm(tmp_path):
    # the fit's parallelism on a cluster: a round's candidates are SLURM jobs of their own, and
    # on a node with two free CPUs the two of a round run at once (their times overlap)
    (tmp_path / "workflow").mkdir()
    workdir = copy_workflow(tmp_path / "workflow")
    configfile = synthetic_fit(workdir, rounds=2, population=2)
    scores = [f"results/fit/pioneer/round0/candidate{i}.json" for i in range(2)]  # round 0's, not the next
    output, run_id = _slurm(workdir, scores, configfile)
    assert all((workdir / score).is_file() for score in scores)
    seen = _run("squeue", "--states=all", "--noheader", "--name", run_id, "--format=%k|%T|%S|%e")
    candidates = []
    for line in seen.stdout.splitlines():
        comment, state, begin, end = line.split("|")
        if comment.startswith("rule_fit_candidate"):
            assert state == "COMPLETED", seen.stdout
            candidates.append((datetime.fromisoformat(begin), datetime.fromisoformat(end)))
    assert len(candidates) == 2, seen.stdout + seen.stderr
    (start_a, end_a), (start_b, end_b) = candidates
    assert max(start_a, start_b) < min(end_a, end_b), f"round 0's candidates ran one after the other: {candidates}"
    print(f"SLURM fit round: candidates {candidates}")
