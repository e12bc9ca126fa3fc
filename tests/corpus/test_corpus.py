"""The corpus of bad inputs and conditions: every case runs the real `topgrasp` command.

Each folder `cases/<case-name>/` holds small input files and `case.yaml`:

    why: one line, what the case is
    argv: [detect, "{case}/bad.pcd", -o, "{out}/x.json"]
    exit: 1                     # the exit code expected
    stderr: 'regex'             # re.search on stderr, which must be this one line;
                                # no `stderr`: stderr must be empty
    before: {x.json: "mine"}    # optional: files made in {out} first
    writes: [x.json, x.md]      # optional: what the run may create or replace in {out}
                                # (glob patterns); anything else there must stay as it was
    signal: TERM                # optional: sent once the command has installed its signal
    after: 1.0                  #   handlers, `after` seconds later (default 1)
    fsize: 20000                # optional: the file size limit (RLIMIT_FSIZE, bytes): a
                                #   write past it fails as on a full disk
    xfail: reason               # optional: a known bug, not fixed yet (strict: a case that
                                #   starts to pass must lose this line)

In argv, `{case}` is a temporary copy of the case's folder, `{out}` an empty temporary
folder (the command's working directory too) and `{samples}` the repository's data/samples.
When the folder holds `make.py`, `python make.py OUT SAMPLES` runs first inside the copy
(cwd), to make binary inputs, FIFOs or whatever the case needs.

Each run must: exit with `exit`; print at most the one stderr line, without "Traceback" or
"internal error"; leave the copy of the case folder exactly as it was (inputs are never
written) and {out} as it was but for `writes` (no temporary file, an earlier result intact);
stay under MEMORY_CAP of resident memory (it is killed past it; the peak, over the command
and the processes it waited for, is wait4's ru_maxrss) and TIME_CAP seconds. The issue's
bound, "no input of under 1 MB makes any command use more than 500 MB or 30 s", is checked
so, on every command the corpus runs.

Why resident memory and not `prlimit --as`: a healthy `detect` reserves 510 MB of address
space with one BLAS thread and 80 MB more per further thread (OpenBLAS buffers, thread
stacks; 590 MB on this 2-core machine) while it uses 120 MB, so an address-space cap of 500
MB fails healthy runs, and would fail more of them the more cores a machine has.

Cases run two at a time (each process pays about a second of imports).
"""

from __future__ import annotations

import fnmatch
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from tests import command

CASES = Path(__file__).resolve().parent / "cases"
SAMPLES = command.ROOT / "data" / "samples"
MEMORY_CAP = 500 * 2**20  # bytes of resident memory
TIME_CAP = 30.0  # seconds
WORKERS = 2
KEYS = {"why", "argv", "exit", "stderr", "before", "writes", "signal", "after", "fsize", "xfail"}
REQUIRED = {"why", "argv", "exit"}


def case_names() -> list[str]:
    return sorted(p.name for p in CASES.iterdir() if (p / "case.yaml").is_file())


def load_case(name: str) -> dict:
    case = yaml.safe_load((CASES / name / "case.yaml").read_text())
    assert isinstance(case, dict), f"{name}/case.yaml: not a mapping"
    assert REQUIRED <= set(case) <= KEYS, (
        name,
        sorted(set(case) - KEYS),
        sorted(REQUIRED - set(case)),
    )
    return case


@dataclass
class Outcome:
    code: int
    stdout: str
    stderr: str
    seconds: float
    peak_rss: int  # bytes
    killed: str | None  # why the runner stopped it, if it did
    changed: list[str]  # what differs from before in the case copy and in {out}


def snapshot(folder: Path) -> dict[str, tuple]:
    """Every entry below `folder`: its kind and content (a FIFO or device is never opened)."""
    entries = {}
    for path in sorted(folder.rglob("*")):
        st = path.lstat()
        rel = str(path.relative_to(folder))
        if path.is_symlink():
            entries[rel] = ("link", os.readlink(path))
        elif path.is_dir():
            entries[rel] = ("dir",)
        elif path.is_file():
            entries[rel] = ("file", path.read_bytes())
        else:
            entries[rel] = ("special", st.st_mode, st.st_rdev, st.st_ino)
    return entries


def differences(before: dict, after: dict, allowed=()) -> list[str]:
    """The entries that appeared, vanished or changed, but those `allowed` (glob patterns;
    a folder holding an allowed path may appear too)."""

    def ok(rel: str) -> bool:
        return any(fnmatch.fnmatch(rel, p) or p.startswith(rel + "/") for p in allowed)

    return [
        rel
        for rel in sorted(set(before) | set(after))
        if before.get(rel) != after.get(rel) and not ok(rel)
    ]


def has_handler(pid: int, sig: signal.Signals) -> bool:
    """Whether the process catches `sig` (its handlers installed: `topgrasp` is running)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = int(re.search(r"^SigCgt:\s*([0-9a-f]+)", status, re.MULTILINE).group(1), 16)
    return bool(caught >> (sig - 1) & 1)


def resident(pid: int) -> int:
    """Bytes of resident memory of a running process (0 when it is gone)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0
    found = re.search(r"^VmRSS:\s*(\d+) kB", status, re.MULTILINE)
    return int(found.group(1)) * 1024 if found else 0


def run_case(name: str) -> Outcome:
    case = load_case(name)
    with tempfile.TemporaryDirectory(prefix=f"corpus-{name}-") as tmp:
        copy, out = Path(tmp) / "case", Path(tmp) / "out"
        shutil.copytree(CASES / name, copy, symlinks=True)
        out.mkdir()
        for rel, text in (case.get("before") or {}).items():
            (out / rel).parent.mkdir(parents=True, exist_ok=True)
            (out / rel).write_text(text)
        if (copy / "make.py").exists():
            subprocess.run(
                [sys.executable, "make.py", str(out), str(SAMPLES)],
                cwd=copy,
                env=command.env(),
                check=True,
                timeout=60,
            )
        before = {"case": snapshot(copy), "out": snapshot(out)}
        args = [
            str(a)
            .replace("{case}", str(copy))
            .replace("{out}", str(out))
            .replace("{samples}", str(SAMPLES))
            for a in case["argv"]
        ]
        setup = (
            ""
            if "fsize" not in case
            else f"import resource\nresource.setrlimit(resource.RLIMIT_FSIZE, "
            f"({case['fsize']}, {case['fsize']}))"
        )
        stop = None if "signal" not in case else signal.Signals[f"SIG{case['signal']}"]
        with open(Path(tmp) / "stdout", "w+") as o, open(Path(tmp) / "stderr", "w+") as e:
            start = time.monotonic()
            child = subprocess.Popen(
                [*command.argv(setup), *args], cwd=out, env=command.env(), stdout=o, stderr=e
            )
            status, usage, killed, ready = None, None, None, None
            while status is None:
                pid, wait_status, ru = os.wait4(child.pid, os.WNOHANG)
                if pid:
                    status, usage = wait_status, ru
                    break
                elapsed = time.monotonic() - start
                if killed is None and resident(child.pid) > MEMORY_CAP:
                    killed = f"more than {MEMORY_CAP >> 20} MB resident"
                elif killed is None and elapsed > TIME_CAP:
                    killed = f"more than {TIME_CAP:.0f} s"
                if killed is not None:
                    child.kill()
                if stop is not None and ready is None and has_handler(child.pid, stop):
                    ready = elapsed
                if (
                    stop is not None
                    and ready is not None
                    and (elapsed > ready + float(case.get("after", 1.0)))
                ):
                    child.send_signal(stop)
                    stop = None
                time.sleep(0.02)
            child.returncode = os.waitstatus_to_exitcode(status)  # Popen must not wait
            seconds = time.monotonic() - start
            o.seek(0)
            e.seek(0)
            stdout, stderr = o.read(), e.read()
        changed = ["case/" + r for r in differences(before["case"], snapshot(copy))] + [
            "out/" + r for r in differences(before["out"], snapshot(out), case.get("writes") or ())
        ]
        return Outcome(
            child.returncode, stdout, stderr, seconds, usage.ru_maxrss * 1024, killed, changed
        )


class Runs:
    """The cases' runs, WORKERS at a time on threads (each waits on its process)."""

    def __init__(self, names: list[str]):
        self.pool = ThreadPoolExecutor(WORKERS)
        self.futures = {name: self.pool.submit(run_case, name) for name in names}

    def __getitem__(self, name: str) -> Outcome:
        if name not in self.futures:
            self.futures[name] = self.pool.submit(run_case, name)
        return self.futures[name].result()


@pytest.fixture(scope="module")
def outcomes(request):
    """Every case this pytest run tests (all, or those -k picks), started at once; a test
    waits for its own."""
    names = [
        item.callspec.params["name"]
        for item in request.session.items
        if item.module is sys.modules[__name__]
        and hasattr(item, "callspec")
        and "name" in item.callspec.params
    ]
    runs = Runs(names)
    yield runs
    runs.pool.shutdown(cancel_futures=True)


@pytest.mark.parametrize("name", case_names())
def test_case(name, outcomes, request):
    case = load_case(name)
    if case.get("xfail"):
        request.applymarker(pytest.mark.xfail(reason=case["xfail"], strict=True))
    if "signal" in case and not Path("/proc/self/status").exists():
        pytest.skip("needs /proc to see when the command's signal handlers are in place")
    got = outcomes[name]
    shown = f"{case['why']}\nexit {got.code}\nstderr: {got.stderr!r}\nstdout: {got.stdout[-500:]!r}"
    assert got.killed is None, f"killed: {got.killed}\n{shown}"
    assert got.code == case["exit"], shown
    assert "Traceback" not in got.stderr and "internal error" not in got.stderr, shown
    if case.get("stderr") is None:
        assert got.stderr == "", shown
    else:
        lines = got.stderr.splitlines()
        assert len(lines) == 1, shown
        assert re.search(case["stderr"], lines[0]), shown
    assert got.changed == [], f"changed: {got.changed}\n{shown}"
    assert got.peak_rss < MEMORY_CAP, f"peak {got.peak_rss >> 20} MB\n{shown}"
    assert got.seconds < TIME_CAP, shown


def test_the_corpus_has_every_exit_code_of_the_table():
    from cli.app import EXIT_CODES

    expected = {
        load_case(name)["exit"] for name in case_names() if not load_case(name).get("xfail")
    }
    assert set(EXIT_CODES) <= expected, sorted(set(EXIT_CODES) - expected)
    assert expected <= set(EXIT_CODES), sorted(expected - set(EXIT_CODES))  # documented


def test_the_corpus_runs_every_command():
    from typer.main import get_command

    from cli.main import app

    def paths(group, prefix=()):
        for name, sub in getattr(group, "commands", {}).items():
            if getattr(sub, "commands", None):
                yield from paths(sub, prefix + (name,))
            else:
                yield prefix + (name,)

    run = {tuple(load_case(name)["argv"][:2]) for name in case_names()} | {
        tuple(load_case(name)["argv"][:1]) for name in case_names()
    }
    missing = [" ".join(p) for p in paths(get_command(app)) if p not in run]
    assert not missing, missing
