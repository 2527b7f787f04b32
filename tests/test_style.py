"""The Snakemake files stay formatted by snakefmt (pinned in requirements.txt, settings in pyproject.toml)."""
import subprocess
import sys

from conftest import ROOT


def test_snakemake_files_are_snakefmt_clean():
    result = subprocess.run([sys.executable, "-m", "snakefmt", "--check", "--diff", "Snakefile", "rules"], cwd=ROOT,
                            capture_output=True, text=True)
    assert result.returncode == 0, f"run snakefmt Snakefile rules/:\n{result.stdout[-4000:]}{result.stderr[-2000:]}"
