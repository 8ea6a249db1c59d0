"""One writer per directory: an exclusive lock file that cannot outlive its process.

`DIR/.lock` is created with O_CREAT | O_EXCL (atomic on local filesystems and on NFS v3+, where `flock`
is not to be trusted) and holds its holder's host, pid, process start time and the time it was taken.
While held, a daemon thread touches it every `HEARTBEAT_S` seconds. A lock is stale, and is taken over,
when its holder is a process of this host that no longer exists (a SIGKILLed run can be resumed at once),
or, for a holder on another host, when its heartbeat is older than `STALE_S`. A live holder on another
host whose heartbeat stopped less than `STALE_S` ago can only be removed with `--break-lock`.
A process may take a lock it already holds again (the trainer inside `lcsac train`, for example).
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import threading
import time
import uuid
from pathlib import Path

LOCK_FILE = ".lock"
HEARTBEAT_S = 30.0
STALE_S = 300.0  # a foreign host's lock with no heartbeat for this long is stale


class LockError(RuntimeError):
    """The directory is held by another live writer; the message names it."""


def _start_time(pid: int) -> str | None:
    """The process's start time in clock ticks since boot (Linux), to tell a reused pid apart."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[19]
    except (OSError, IndexError):
        return None


def _alive(pid: int, started: str | None) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # exists, another user's
    return started is None or _start_time(pid) in (None, started)


def read_holder(directory: str | Path) -> dict | None:
    """The lock's holder as recorded ({host, pid, since, ...}, plus `heartbeat_age_s`), or None."""
    path = Path(directory) / LOCK_FILE
    try:
        holder = json.loads(path.read_text())
        holder["heartbeat_age_s"] = max(0.0, time.time() - path.stat().st_mtime)
        return holder
    except (OSError, ValueError):
        return None


def holder_is_live(holder: dict) -> bool:
    """A holder on this host whose process exists, or on another host with a recent heartbeat."""
    if holder.get("host") == socket.gethostname():
        return _alive(int(holder.get("pid", -1)), holder.get("started"))
    return holder.get("heartbeat_age_s", 0.0) < STALE_S


def describe(holder: dict) -> str:
    since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(holder.get("since", 0)))
    return f"pid {holder.get('pid')} on {holder.get('host')} since {since}"


_HELD: dict[Path, DirectoryLock] = {}  # locks this process holds, for re-entry


class DirectoryLock:
    """An exclusive lock on `directory` (created if missing); use as a context manager or acquire/release."""

    def __init__(self, directory: str | Path, break_lock: bool = False) -> None:
        self.directory = Path(directory).resolve()
        self.path = self.directory / LOCK_FILE
        self.break_lock = break_lock
        self.token = uuid.uuid4().hex
        self._depth = 0
        self._made = False
        self._entered: DirectoryLock | None = None  # what __enter__ acquired (this lock, or the one held)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def acquire(self) -> DirectoryLock:
        held = _HELD.get(self.directory)
        if held is not None and held._owned():
            held._depth += 1
            return held
        self._made = not self.directory.exists()  # removed again at release if nothing else was written
        for _ in range(3):
            try:
                self.directory.mkdir(parents=True, exist_ok=True)
                created = self._create()
            except OSError as e:
                raise LockError(f"{self.directory}: cannot write there ({e.strerror or e})") from None
            if created:
                break
            holder = read_holder(self.directory)
            if holder is None:  # vanished, or being written: try again
                time.sleep(0.05)
                continue
            if holder_is_live(holder) and not (self.break_lock and holder.get("host") != socket.gethostname()):
                hint = " (if that host is gone, --break-lock removes the lock)" if holder.get("host") != \
                    socket.gethostname() else ""
                raise LockError(f"{self.directory}: in use by {describe(holder)}{hint}")
            self._remove_stale(holder)
        else:
            raise LockError(f"{self.directory}: could not take {LOCK_FILE} (another process keeps taking it)")
        self._depth = 1
        _HELD[self.directory] = self
        self._thread = threading.Thread(target=self._heartbeat, daemon=True, name="lcsac-lock-heartbeat")
        self._thread.start()
        return self

    def release(self) -> None:
        self._depth -= 1
        if self._depth > 0:
            return
        self._stop.set()
        _HELD.pop(self.directory, None)
        if self._owned():
            self.path.unlink(missing_ok=True)
        if self._made:
            with contextlib.suppress(OSError):  # not empty: the run wrote its files
                self.directory.rmdir()

    def __enter__(self) -> DirectoryLock:
        self._entered = self.acquire()  # this lock, or the one this process already holds (re-entry)
        return self._entered

    def __exit__(self, *exc) -> None:
        self._entered.release()

    # ------------------------------------------------------------------ internals
    def _create(self) -> bool:
        record = {"host": socket.gethostname(), "pid": os.getpid(), "started": _start_time(os.getpid()),
                  "since": time.time(), "token": self.token}
        try:
            fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            return False
        with os.fdopen(fd, "w") as f:
            json.dump(record, f)
            f.flush()
            os.fsync(f.fileno())
        return True

    def _owned(self) -> bool:
        holder = read_holder(self.directory)
        return holder is not None and holder.get("token") == self.token

    def _remove_stale(self, holder: dict) -> None:
        """Move a stale lock aside (a rename, so that two takers cannot both remove a fresh one)."""
        aside = self.path.with_name(f"{LOCK_FILE}.stale-{self.token}")
        try:
            os.rename(self.path, aside)
        except FileNotFoundError:
            return
        try:
            taken = json.loads(aside.read_text())
        except (OSError, ValueError):
            taken = {}
        if taken and taken.get("token") != holder.get("token"):  # someone's fresh lock: put it back
            with contextlib.suppress(OSError):
                os.link(aside, self.path)
        aside.unlink(missing_ok=True)

    def _heartbeat(self) -> None:
        while not self._stop.wait(HEARTBEAT_S):
            try:
                os.utime(self.path)
            except OSError:
                return


def hold(directory: str | Path, break_lock: bool = False) -> DirectoryLock:
    """`with hold(run_dir): ...`: the exclusive lock on a run or results directory."""
    return DirectoryLock(directory, break_lock)
