"""Each fuzz target (fuzz/run.py) runs a second on its seed corpus without a crash, so
that `make fuzz` stays runnable and the seeds stay valid inputs (issue 10)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from fuzz.targets import TARGETS

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_fuzz_target_runs_briefly_without_a_crash(name, tmp_path):
    pytest.importorskip("atheris")
    (tmp_path / "work").mkdir()
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            [str(ROOT)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
        ),
    }
    run = subprocess.run(
        [
            sys.executable,
            str(ROOT / "fuzz" / "run.py"),
            name,
            "-max_total_time=1",
            "-rss_limit_mb=2048",
            "-timeout=30",
            f"-artifact_prefix={tmp_path}/",
            str(tmp_path / "work"),
            str(ROOT / "fuzz" / "corpus" / name),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"], run.stderr[-3000:]


@pytest.mark.parametrize("name", sorted(TARGETS))
def test_seeds_are_valid_inputs(name):
    seeds = sorted((ROOT / "fuzz" / "corpus" / name).iterdir())
    assert seeds
    for seed in seeds:
        TARGETS[name](seed.read_bytes())
