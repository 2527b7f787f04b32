"""The code stays formatted and linted: the Python by ruff, the Snakemake files by snakefmt (both pinned in
requirements.txt, settings in pyproject.toml)."""

import subprocess
import sys
from pathlib import Path

from conftest import ROOT


def test_snakemake_files_are_snakefmt_clean():
    result = subprocess.run(
        [sys.executable, "-m", "snakefmt", "--check", "--diff", "Snakefile", "rules"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, f"run snakefmt Snakefile rules/:\n{result.stdout[-4000:]}{result.stderr[-2000:]}"


def ruff(*args):
    # ruff sits beside this interpreter in the virtual environment
    return subprocess.run(
        [str(Path(sys.executable).with_name("ruff")), *args], cwd=ROOT, capture_output=True, text=True
    )


def test_python_is_ruff_formatted():
    result = ruff("format", "--check", "--diff", ".")
    assert result.returncode == 0, f"run ruff format .:\n{result.stdout[-4000:]}{result.stderr[-2000:]}"


def test_python_is_ruff_lint_clean():
    result = ruff("check", ".")
    assert result.returncode == 0, f"run ruff check --fix .:\n{result.stdout[-4000:]}{result.stderr[-2000:]}"
