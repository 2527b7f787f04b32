"""The file audit of traversability.workflow.run_script: what a job opened for reading, written
per job, so that tests/test_workflow.py can check it against the rule's inputs."""

import json
import subprocess
import sys
import textwrap

# an audit hook stays for the life of its interpreter: each case runs in a fresh one
JOB = textwrap.dedent("""
    import os, sys, tempfile, types
    import numpy as np, pandas as pd
    from traversability.io import read_parquet, write_parquet
    from traversability.workflow import run_script, reading

    write_parquet(pd.DataFrame({"a": [1, 2]}), "before.parquet")     # before the audit: not recorded
    np.save("array.npy", np.zeros(3))
    open("text.txt", "w").write("x")
    open("child.txt", "w").write("z")

    class Names(list):
        def items(self):
            return dict(self.named).items()

    def names(values, **named):
        out = Names(values)
        out.named = named
        return out

    def main(snakemake):
        read_parquet("before.parquet")                 # pyarrow reads the handle Python opened
        np.load("array.npy")
        open("text.txt").read()
        os.close(os.open("text.txt", os.O_RDONLY))
        reading("urdf.urdf")                           # a C reader's file, announced
        open("written.txt", "w").write("y")            # written only: not a read
        os.close(tempfile.mkstemp(dir=".", prefix="new.")[0])  # created new (O_EXCL): nothing to read
        child = os.fork()                              # a forked worker's reads count as the job's
        if child == 0:
            open("child.txt").read()
            os._exit(0)
        os.waitpid(child, 0)

    job = types.SimpleNamespace(rule="toy", wildcards=names([], map="m"), input=names(["before.parquet"]),
                                output=names(["written.txt"]), log=names([]), threads=1)
    run_script(main, job)
""")


def run_job(tmp_path, audit: bool):
    env = {"TRAVERSABILITY_AUDIT": str(tmp_path / "audit")} if audit else {}
    import os

    result = subprocess.run(
        [sys.executable, "-c", JOB], cwd=tmp_path, capture_output=True, text=True, env={**os.environ, **env}
    )
    assert result.returncode == 0, result.stderr
    return sorted((tmp_path / "audit").glob("*.json")) if audit else []


def test_a_job_under_audit_lists_the_files_it_opened_for_reading(tmp_path):
    (record_file,) = run_job(tmp_path, audit=True)
    record = json.loads(record_file.read_text())
    assert record["rule"] == "toy" and record["wildcards"] == {"map": "m"}
    assert record["input"] == ["before.parquet"] and record["output"] == ["written.txt"]
    opened = [name.removeprefix(str(tmp_path) + "/") for name in record["opened"]]
    for name in ("before.parquet", "array.npy", "text.txt", "urdf.urdf", "child.txt"):
        assert name in opened, (name, opened)
    assert opened.count("text.txt") == 1  # each file once
    assert "written.txt" not in opened
    assert not [name for name in opened if name.startswith("new.")]
    assert not [name for name in opened if name.startswith("audit/")]  # nor the audit's own files
    assert not list((tmp_path / "audit").glob("*.reads"))  # the stream of reads is folded into the record


def test_without_the_variable_nothing_is_recorded(tmp_path):
    run_job(tmp_path, audit=False)
    assert not (tmp_path / "audit").exists()
