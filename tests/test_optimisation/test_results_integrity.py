"""A results folder stays whole: one run at a time (a lock), resume only into the same study,
cases.csv recovered only by cutting a torn last line, a refused run writes nothing, file
system errors and signals end in one line, and nothing already written is lost."""

from __future__ import annotations

import builtins
import errno
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from conftest import run_cli

from design.loader import ROOT
from optimisation.results.rows import read_cases, read_header

SMOKE = ROOT / "studies" / "smoke.yaml"
QUIET_ARGS = ["--override", "outputs.report=false", "--override", "outputs.plots=false"]
LOCK_NAME = ".armopt.lock"


def _smoke(out: Path, *args: str):
    """`armopt run` of the smoke study without plots or report, in this process."""
    return run_cli("run", SMOKE, "--out", out, "--quiet", *QUIET_ARGS, *args)


def _one_line(err: str) -> str:
    """The one line a refused or failed command prints (and no traceback)."""
    assert "Traceback" not in err, err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    return lines[0]


def _rows_by_id(out: Path) -> dict[str, dict]:
    """cases.csv by case id, as text, without the wall-clock columns."""
    header = [c for c in read_header(out) if c != "seconds" and not c.endswith("_seconds")]
    rows = read_cases(out)
    assert len({r.case_id for r in rows}) == len(rows), "duplicate case ids"
    return {r.case_id: r.cells(header) for r in rows}


def _data_lines(path: Path) -> int:
    try:
        return max(0, path.read_bytes().count(b"\n") - 1)
    except FileNotFoundError:
        return 0


@pytest.fixture
def partial(smoke_run, tmp_path) -> Path:
    """A results folder of the smoke study interrupted after 15 of its 22 rows."""
    _, full, _ = smoke_run
    out = tmp_path / "partial"
    out.mkdir()
    shutil.copy(full / "study.resolved.yaml", out)
    lines = (full / "cases.csv").read_bytes().splitlines(keepends=True)
    (out / "cases.csv").write_bytes(b"".join(lines[:16]))
    return out


def _insert_line(path: Path, index: int, line: bytes) -> bytes:
    """cases.csv with ``line`` inserted before line ``index`` (0: the header); its bytes."""
    lines = path.read_bytes().splitlines(keepends=True)
    lines.insert(index, line)
    path.write_bytes(b"".join(lines))
    return path.read_bytes()


# --- 1. one run at a time -------------------------------------------------------------------

HOLDER = textwrap.dedent(
    """
    import fcntl, os, sys
    fd = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT, 0o644)
    fcntl.flock(fd, fcntl.LOCK_EX)
    os.ftruncate(fd, 0)
    os.write(fd, str(os.getpid()).encode())
    print("locked", flush=True)
    sys.stdin.read()  # holds the lock until the test closes stdin
    """
)


def test_a_folder_in_use_is_refused_naming_the_holder(partial):
    before = (partial / "cases.csv").read_bytes()
    holder = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(partial / LOCK_NAME)],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        result = _smoke(partial, "--resume")
        assert result.code == 2, result.err
        line = _one_line(result.err)
        assert str(holder.pid) in line and str(partial) in line
        report = run_cli("report", partial)
        assert report.code == 2 and str(holder.pid) in _one_line(report.err)
        assert (partial / "cases.csv").read_bytes() == before  # nothing written
        assert not (partial / "pareto.csv").exists()
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    assert _smoke(partial, "--resume").code == 0  # free again
    assert len(read_cases(partial)) == 22


# --- 2. resume only into the same study -----------------------------------------------------


def test_resume_without_the_resolved_study_is_refused(partial):
    (partial / "study.resolved.yaml").unlink()
    before = (partial / "cases.csv").read_bytes()
    result = _smoke(partial, "--resume", "--override", "evaluation.payloads_kg=[0]")
    assert result.code == 2
    assert "study.resolved.yaml" in _one_line(result.err)
    assert (partial / "cases.csv").read_bytes() == before
    assert not (partial / "study.resolved.yaml").exists()


@pytest.mark.parametrize("text", ["study: [unclosed\n", "", "- a\n- b\n", "study: 3\n"])
def test_a_broken_resolved_study_is_refused(partial, text):
    (partial / "study.resolved.yaml").write_text(text)
    before = (partial / "cases.csv").read_bytes()
    result = _smoke(partial, "--resume")
    assert result.code == 2
    assert "study.resolved.yaml" in _one_line(result.err)
    report = run_cli("report", partial)
    assert report.code == 2
    assert "study.resolved.yaml" in _one_line(report.err)
    assert (partial / "cases.csv").read_bytes() == before
    assert (partial / "study.resolved.yaml").read_text() == text


# --- 3. cases.csv: only a torn last line is cut ---------------------------------------------


def _garbage(header: list[str], column: str, text: str) -> bytes:
    """A line with the header's number of fields whose ``column`` holds ``text``."""
    cells = {c: "1.0" for c in header} | {"case_id": "s9999", "stage": "sweep"}
    cells |= {"generation": "", "feasible": "true", "failed": "false", "reason": ""}
    cells[column] = text
    return (",".join(cells[c] for c in header) + "\n").encode()


@pytest.mark.parametrize(
    ("kind", "where"),
    [
        ("fields", 6),  # a garbage line in the middle
        ("quote", 6),  # one that opens a quoted field
        ("number", 6),
        ("feasible", 6),
        ("generation", 6),
        ("stage", 6),
        ("bytes", 6),
        ("number", None),  # the last line: whole, so not torn, but not a row either
        ("feasible", None),
    ],
)
def test_a_line_armopt_did_not_write_is_refused_and_kept(partial, kind, where):
    cases = partial / "cases.csv"
    header = read_header(partial)
    line = {
        "fields": b"this is not, a row\n",
        "quote": b'this is not,"a row\n',
        "number": _garbage(header, "counterweight_mass_kg", "abc"),
        "feasible": _garbage(header, "feasible", "maybe"),
        "generation": _garbage(header, "generation", "x"),
        "stage": _garbage(header, "stage", "later"),
        "bytes": _garbage(header, "reason", "").replace(b"s9999", b"s\xff\xfe9"),  # not UTF-8
    }[kind]
    lines = cases.read_bytes().count(b"\n")
    index = where if where is not None else lines
    before = _insert_line(cases, index, line)
    for args in (("--resume",), ("--resume", "--workers", "2")):
        result = _smoke(partial, *args)
        assert result.code == 2, result.err
        message = _one_line(result.err)
        assert str(cases) in message and f"line {index + 1}" in message, message
        assert cases.read_bytes() == before  # not a byte rewritten
    report = run_cli("report", partial)
    assert report.code == 2
    assert f"line {index + 1}" in _one_line(report.err)
    assert cases.read_bytes() == before


def test_a_torn_last_line_is_cut_and_report_ignores_it(partial, smoke_run):
    cases = partial / "cases.csv"
    whole = cases.read_bytes()
    header = read_header(partial)
    cases.write_bytes(whole + _garbage(header, "reason", "")[:40])  # no newline
    report = run_cli("report", partial)
    assert report.code == 0, report.err
    assert cases.read_bytes() == whole + _garbage(header, "reason", "")[:40]  # read, not cut
    cases.write_bytes(whole + b"g001-000,optimise,1,0.5\n")  # too few fields: torn
    assert _smoke(partial, "--resume").code == 0
    _, full, _ = smoke_run
    assert _rows_by_id(partial) == _rows_by_id(full)


# --- 4. Dask at a bad address: one line, nothing written ------------------------------------


def test_dask_address_that_is_not_one_is_refused(tmp_path):
    pytest.importorskip("dask.distributed")
    out = tmp_path / "out"
    result = _smoke(out, "--dask", "not a url")
    assert result.code == 2
    assert "--dask" in _one_line(result.err)
    assert not out.exists()


@pytest.mark.slow  # waits for the connection timeout, twice
def test_dask_scheduler_that_does_not_answer_writes_nothing(tmp_path, monkeypatch):
    pytest.importorskip("dask.distributed")
    from optimisation.search import executors

    # The refusal is the same at any timeout; the shipped 5 s would idle a core for 10 s.
    monkeypatch.setattr(executors, "DASK_CONNECT_SECONDS", 1)
    out = tmp_path / "out"
    result = _smoke(out, "--dask", "tcp://127.0.0.1:1")
    assert result.code == 1
    assert "tcp://127.0.0.1:1" in _one_line(result.err)
    assert not out.exists()  # the folder as it was: absent
    out.mkdir()
    result = _smoke(out, "--dask", "tcp://127.0.0.1:1")
    assert result.code == 1
    assert sorted(out.iterdir()) == []  # and an empty one stays empty
    assert _smoke(out).code == 0  # a fresh run is not blocked


# --- 5. file system errors ------------------------------------------------------------------


def test_out_under_a_file_or_that_is_a_file_is_refused(tmp_path):
    afile = tmp_path / "afile"
    afile.write_text("mine\n")
    for out in (afile / "sub", afile):
        result = _smoke(out)
        assert result.code == 2
        assert str(afile) in _one_line(result.err)
    assert afile.read_text() == "mine\n"


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores permissions (simulated below)")
def test_a_read_only_folder_is_refused(tmp_path):
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o500)
    try:
        result = _smoke(out)
        assert result.code == 2
        assert str(out) in _one_line(result.err)
        assert sorted(out.iterdir()) == []
    finally:
        out.chmod(0o700)


def test_a_folder_that_refuses_writes_is_refused(tmp_path, monkeypatch):
    """A read-only folder, simulated (root ignores permissions): every open for writing
    of a path inside it raises PermissionError."""
    out = tmp_path / "ro"
    out.mkdir()
    real_open, real_os_open = builtins.open, os.open

    def inside(path) -> bool:
        return isinstance(path, str | Path) and Path(os.path.abspath(path)).is_relative_to(out)

    def fake_open(file, mode="r", *args, **kwargs):
        if inside(file) and any(m in mode for m in "wax+"):
            raise PermissionError(errno.EACCES, "Permission denied", str(file))
        return real_open(file, mode, *args, **kwargs)

    def fake_os_open(path, flags, *args, **kwargs):
        if inside(path) and flags & (os.O_WRONLY | os.O_RDWR | os.O_CREAT):
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_os_open(path, flags, *args, **kwargs)

    monkeypatch.setattr(builtins, "open", fake_open)
    monkeypatch.setattr(os, "open", fake_os_open)
    result = _smoke(out)
    monkeypatch.undo()
    assert result.code == 2
    assert str(out) in _one_line(result.err)
    assert sorted(out.iterdir()) == []


def test_a_full_disk_ends_in_one_line_and_keeps_whole_rows(tmp_path, monkeypatch, smoke_run):
    """The disk fills after the header and five rows: every later write (and fsync) of
    cases.csv fails with ENOSPC.  One line, exit 1, five whole rows; --resume completes."""
    out = tmp_path / "full"
    real_write, real_fsync = os.write, os.fsync
    writes = {"n": 0}

    def is_cases(fd: int) -> bool:
        try:
            return os.readlink(f"/proc/self/fd/{fd}").endswith("cases.csv")
        except OSError:
            return False

    def full() -> OSError:
        return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    def fake_write(fd, data):
        if is_cases(fd):
            writes["n"] += 1
            if writes["n"] > 6:
                raise full()
        return real_write(fd, data)

    def fake_fsync(fd):
        if is_cases(fd) and writes["n"] > 6:
            raise full()
        return real_fsync(fd)

    monkeypatch.setattr(os, "write", fake_write)
    monkeypatch.setattr(os, "fsync", fake_fsync)
    result = _smoke(out)
    monkeypatch.undo()
    assert result.code == 1
    line = _one_line(result.err)
    assert "No space left on device" in line and "--resume" in line, line
    text = (out / "cases.csv").read_text()
    assert text.endswith("\n") and text.count("\n") == 1 + 5
    assert _smoke(out, "--resume").code == 0
    _, reference, _ = smoke_run
    assert _rows_by_id(out) == _rows_by_id(reference)


# --- 6. signals: the workers end with their parent, one line, resumable ---------------------

LONG_ARGS = ["--override", "optimiser.generations=40"]  # 1 + 9 + 240 cases


def _start(out: Path, log, **popen) -> subprocess.Popen:
    """`armopt run` of the long smoke study on two workers, in a new process."""
    cmd = [sys.executable, "-m", "optimisation.cli", "run", str(SMOKE), "--out", str(out)]
    cmd += ["--quiet", "--workers", "2", *QUIET_ARGS, *LONG_ARGS]
    return subprocess.Popen(cmd, cwd=ROOT, stdout=log, stderr=log, **popen)


def _children_once_running(proc: subprocess.Popen, cases: Path) -> list:
    """The run's child processes, once a few rows are on disk (its workers are up)."""
    psutil = pytest.importorskip("psutil")
    deadline = time.monotonic() + 120
    while _data_lines(cases) < 5 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert proc.poll() is None, "the run ended before it could be signalled"
    children = psutil.Process(proc.pid).children(recursive=True)
    assert len(children) >= 3, children  # the two workers, their forkserver (and the tracker)
    return children


def _interrupted(out: Path, tmp_path: Path, interrupt, **popen):
    """Start the long run, ``interrupt(proc, children)`` once its workers are up, and wait
    for it to end (killed if it does not): (process, its children, what it printed)."""
    log_path = tmp_path / "log"
    with open(log_path, "wb") as log:
        proc = _start(out, log, **popen)
        try:
            children = _children_once_running(proc, out / "cases.csv")
            interrupt(proc, children)
            proc.wait(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
    return proc, children, log_path.read_text()


def _assert_all_gone(children: list) -> None:
    """Every child has ended (waiting generously for the last to notice); kill leftovers."""
    psutil = pytest.importorskip("psutil")
    _, alive = psutil.wait_procs(children, timeout=30)
    for p in alive:
        p.kill()
    assert not alive, f"orphaned: {alive}"


@pytest.mark.slow  # a two-worker run in a subprocess
def test_sigterm_ends_the_workers_with_one_line(tmp_path):
    out = tmp_path / "out"
    proc, children, err = _interrupted(
        out, tmp_path, lambda proc, _: proc.send_signal(signal.SIGTERM)
    )
    _assert_all_gone(children)
    assert proc.returncode in (143, 1), (proc.returncode, err)
    assert "--resume" in _one_line(err)


@pytest.mark.slow  # two runs of 250 cases
def test_ctrl_c_says_how_to_resume_and_resume_completes(tmp_path):
    """Interrupted on two workers and resumed on two, the rows are those of one run
    without a break: a serial one, here in this process, which spares two workers'
    start-up (a pool's rows are a serial run's: test_study.py's
    test_two_workers_give_the_same_rows)."""
    reference = tmp_path / "reference"
    assert _smoke(reference, *LONG_ARGS).code == 0
    out = tmp_path / "out"
    proc, children, err = _interrupted(
        out,
        tmp_path,
        lambda proc, _: os.killpg(proc.pid, signal.SIGINT),  # Ctrl-C: the whole group gets it
        start_new_session=True,  # its own group, like a terminal's
    )
    _assert_all_gone(children)
    assert proc.returncode not in (0, -signal.SIGINT), (proc.returncode, err)
    line = _one_line(err)
    kept = len(read_cases(out))
    assert f"{kept} cases" in line and "--resume" in line, line
    assert _smoke(out, "--resume", "--workers", "2", *LONG_ARGS).code == 0
    assert _rows_by_id(out) == _rows_by_id(reference)


@pytest.mark.slow  # a two-worker run in a subprocess
def test_a_worker_killed_midway_ends_the_run_in_one_line(tmp_path):
    def kill_a_worker(proc, children):
        # a worker: forked by the forkserver, the run's child (as is the resource tracker)
        next(p for p in children if p.ppid() != proc.pid).kill()

    out = tmp_path / "out"
    proc, children, err = _interrupted(out, tmp_path, kill_a_worker)
    _assert_all_gone(children)
    assert proc.returncode == 1, (proc.returncode, err)
    assert "--resume" in _one_line(err)
    assert _data_lines(out / "cases.csv") == len(read_cases(out))  # whole rows only


@pytest.mark.slow  # a two-worker run in a subprocess
def test_a_run_killed_outright_leaves_no_process_behind(tmp_path):
    """SIGKILL: the main process cannot stop its workers; each notices that it is gone and
    ends, and with them their forkserver (which lives while any worker does)."""
    out = tmp_path / "out"
    proc, children, _ = _interrupted(out, tmp_path, lambda proc, _: proc.kill())
    assert proc.returncode == -signal.SIGKILL
    _assert_all_gone(children)


# --- 7. a worker count that is not one ------------------------------------------------------


@pytest.mark.parametrize("workers", ["0", "-3"])
def test_zero_or_negative_workers_is_refused(tmp_path, workers):
    out = tmp_path / "out"
    result = _smoke(out, "--workers", workers)
    assert result.code == 2
    assert "--workers" in result.err and "Traceback" not in result.err
    assert not out.exists()
