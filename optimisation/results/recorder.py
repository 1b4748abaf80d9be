"""The case recorder: cases.csv, one row per evaluated case, appended as it finishes, and
the lock that keeps a results folder to one armopt command at a time.

Every row is written with a single ``write`` of a whole line, and fsync'ed before the
recorder returns (rows that finished together, ``append_rows``, by one fsync), so a run
killed at any moment (even by SIGKILL) leaves complete rows and at most one half-written
last line; a write that fails (a full disk) is cut back to the last whole row.  A recorder with
``resume`` reads the rows already there (any line but a torn last one that armopt did not
write is refused, see ``rows.CasesFile``) and tells the runner which case ids are done; a
fresh one refuses to overwrite an existing file.  Nothing is written until ``open`` (or
``with``), so a run refused or failing before its first case leaves the file as it was.
"""

from __future__ import annotations

import contextlib
import csv
import fcntl
import io
import itertools
import os
from collections.abc import Iterable
from pathlib import Path

from optimisation.results.rows import CaseRow, CasesFile, format_cell, parse_row

#: The lock file inside a results folder: flock'ed by the command using the folder, and
#: holding its pid (so a refused command can say who holds it).
LOCK_NAME = ".armopt.lock"


class RecorderError(Exception):
    """The results folder cannot take this run: it holds another study's cases, another
    command is using it, or it cannot be written."""


class CaseRecorder:
    """Append-only CSV with a fixed header."""

    def __init__(self, path: Path, columns: list[str], *, resume: bool):
        self.path = Path(path)
        self.columns = list(columns)
        # Ids of every recorded case; whole rows only of optimiser cases, which the search
        # reads back per generation (sweep rows are not kept: memory stays flat).
        self.done_ids: set[str] = set()
        self.done: dict[str, CaseRow] = {}
        self._fd: int | None = None
        self._size = 0  # bytes of whole rows in the file: where a failed write is cut back to
        self._found: int | None = None  # the file's size when read back (None: a new file)
        if self.path.exists() and not self.path.is_file():
            raise RecorderError(f"{self.path} is not a file; choose another --out folder")
        if self.path.exists() and not os.access(self.path, os.R_OK | os.W_OK):
            raise RecorderError(f"cannot read and write {self.path}: permission denied")
        if self.path.exists() and self.path.stat().st_size > 0:
            if not resume:
                raise RecorderError(
                    f"{self.path} already holds cases: pass --resume to continue it, "
                    "or choose another --out folder"
                )
            self._recover()

    @staticmethod
    def _line(values: list[str]) -> str:
        buf = io.StringIO()
        csv.writer(buf, lineterminator="\n").writerow(values)
        return buf.getvalue()

    def _recover(self) -> None:
        """Read the whole rows back (CasesError for a line armopt did not write) and note
        where they end; ``open`` cuts a torn last line there."""
        cases = CasesFile(self.path)
        if cases.header != self.columns:
            raise RecorderError(
                f"{self.path} has other columns than this run writes (a different study, or "
                "an armopt version with another metric set); choose another --out folder"
            )
        for row in cases.rows():
            self.done_ids.add(row.case_id)
            if row.stage == "optimise":
                self.done[row.case_id] = row
        self._found, self._size = cases.size, cases.keep

    def open(self) -> CaseRecorder:
        """Start writing: cut a torn last line off a resumed file, or write a new file's
        header.  The first write this recorder makes."""
        if self._fd is not None:
            return self
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
        try:
            self._start(fd)
        except BaseException:
            os.close(fd)
            raise
        return self

    def _start(self, fd: int) -> None:
        """Cut the torn last line found on reading, or write a new file's header."""
        size = os.fstat(fd).st_size
        # The folder is locked, so the file is as it was read; if not, cutting it could
        # drop rows someone else wrote.
        if size != (self._found or 0):
            raise RecorderError(f"{self.path} changed while this run started; run it again")
        self._fd = fd
        if self._found is None:
            self._write(self._line(self.columns))
        elif self._size < size:
            os.ftruncate(fd, self._size)
            os.fsync(fd)

    def _write(self, text: str) -> None:
        """Append ``text`` (whole lines) and fsync it (``_write_all`` of the one text)."""
        self._write_all([text])

    def _write_all(self, texts: list[str]) -> None:
        """Append each text (whole lines) with its own write, then fsync them all once.  If
        that fails (a full disk, a signal mid-write) the file is cut back to its last whole
        text before the error goes on, so a failed write leaves no half row behind (the
        whole ones before it stay, as they would have one fsync each); OSError names the
        file."""
        try:
            for text in texts:
                data = text.encode("utf-8", errors="replace")  # a reason's lone surrogate: '?'
                view = memoryview(data)
                while view:
                    view = view[os.write(self._fd, view) :]
                self._size += len(data)
            os.fsync(self._fd)
        except OSError as exc:
            self._cut_back()
            raise OSError(exc.errno, exc.strerror, str(self.path)) from None
        except BaseException:
            self._cut_back()
            raise

    def _cut_back(self) -> None:
        """Truncate the file to its last whole row, and try to get those to disk."""
        with contextlib.suppress(OSError):  # if it fails, a resumed run cuts the half row
            os.ftruncate(self._fd, self._size)
            os.fsync(self._fd)

    def append(self, row: dict) -> None:
        """Write one case as soon as it finishes."""
        self.append_rows([row])

    def append_rows(self, rows: list[dict]) -> None:
        """Write cases that finished together (a batch's rows) as soon as they arrive: each
        row its own whole-line write, one fsync for them all (the fsync, not the write, is
        a row's cost), so every row is on disk before the next case starts, as with one
        fsync a row.  A failed write keeps (and notes as done) the rows before it."""
        self.open()
        cells = [{c: format_cell(row.get(c)) for c in self.columns} for row in rows]
        lines = [self._line(list(c.values())) for c in cells]
        start = self._size
        try:
            self._write_all(lines)
        finally:
            ends = itertools.accumulate(len(x.encode("utf-8", errors="replace")) for x in lines)
            self._note(c for c, end in zip(cells, ends) if start + end <= self._size)

    def _note(self, cells: Iterable[dict]) -> None:
        """Note rows whose lines are in the file as done."""
        for c in cells:
            self.done_ids.add(c["case_id"])
            if c.get("stage") == "optimise":
                self.done[c["case_id"]] = parse_row(c)

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> CaseRecorder:
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()


class ResultsLock:
    """An exclusive lock on a results folder for one command's life: ``LOCK_NAME`` in the
    folder, flock'ed and holding the holder's pid.  Two runs resuming one folder would
    otherwise both evaluate and append every case.  The kernel drops a flock when its holder
    dies, so a killed run never leaves the folder locked.

    Taking it makes the folder (and missing parents), refusing a path that is, or lies
    under, a file, or cannot be written; releasing it removes the lock file, and the folders
    it made if they are still empty (a run refused before its first row leaves no trace)."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self._fd: int | None = None
        self._made: list[Path] = []

    def __enter__(self) -> ResultsLock:
        self._made = _make_folder(self.folder)
        try:
            self._fd = self._lock()
        except BaseException:
            self._remove_made()
            raise
        return self

    def __exit__(self, *exc) -> None:
        if self._fd is not None:
            # Unlinked while still held: whoever opened it meanwhile sees it is gone when it
            # gets the lock, and retries on a new file (see _lock).
            try:
                self.path.unlink(missing_ok=True)
            finally:
                os.close(self._fd)
                self._fd = None
        self._remove_made()

    def _lock(self) -> int:
        """Open and flock the lock file, write our pid into it; RecorderError if another
        process holds it (naming its pid) or the folder cannot be written."""
        while True:
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o666)
            except OSError as exc:
                raise RecorderError(f"cannot write in {self.folder}: {exc.strerror}") from None
            locked = False
            try:
                if _flock(fd, self.folder) and _same_file(fd, self.path):
                    locked = True
                    os.ftruncate(fd, 0)
                    os.write(fd, f"{os.getpid()}\n".encode())
                    return fd
            except OSError as exc:
                if locked:  # ours (a full disk took the pid): leave no lock file behind
                    with contextlib.suppress(OSError):
                        self.path.unlink(missing_ok=True)
                os.close(fd)
                raise RecorderError(f"cannot write in {self.folder}: {exc.strerror}") from None
            except BaseException:
                os.close(fd)
                raise
            os.close(fd)  # its holder removed it as we opened it: lock the new one

    def _remove_made(self) -> None:
        """Remove the folders this lock made, if nothing was written into them."""
        for folder in reversed(self._made):  # deepest first
            try:
                folder.rmdir()
            except OSError:
                break  # not empty: the run wrote something, keep it (and its parents)
        self._made = []


def _flock(fd: int, folder: Path) -> bool:
    """Take the lock without waiting; RecorderError naming the holder's pid if it is taken."""
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        pid = os.pread(fd, 32, 0).decode("ascii", errors="replace").strip() or "unknown"
        raise RecorderError(
            f"{folder} is in use by another armopt command (pid {pid}); wait for it to end, "
            "or choose another --out folder"
        ) from None
    return True


def _same_file(fd: int, path: Path) -> bool:
    """Whether ``fd`` is still the file at ``path`` (not one unlinked since it was opened)."""
    try:
        here, there = os.fstat(fd), os.stat(path)
    except FileNotFoundError:
        return False
    return (here.st_dev, here.st_ino) == (there.st_dev, there.st_ino)


def _make_folder(folder: Path) -> list[Path]:
    """Make ``folder`` and its missing parents; the folders made, outermost first.  Refused
    (RecorderError, nothing made) if the path is a file, lies under one, or cannot be
    written."""
    missing, existing = [], folder
    while not existing.exists() and existing != existing.parent:
        missing.append(existing)
        existing = existing.parent
    if not existing.is_dir():
        under = "" if existing == folder else f", so {folder} cannot be made"
        raise RecorderError(f"{existing} is a file, not a folder{under}")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise RecorderError(f"cannot write in {existing}: permission denied")
    made: list[Path] = []
    try:
        for path in reversed(missing):
            path.mkdir()
            made.append(path)
    except OSError as exc:
        for path in reversed(made):
            path.rmdir()
        raise RecorderError(f"cannot make {folder}: {exc.strerror}") from None
    return made
