"""One writer per directory: a lock file that appears whole or not at all and cannot outlive its process.

Taking `DIR/.lock`: the record (host, pid, process start time, a token) is written and fsynced into a
temporary file of its own, then published with link(2), which fails where a lock exists: a reader never
sees half a record, and no lock is ever replaced. A lock found there is
- live: its holder is a process of this host that exists, or on another host its heartbeat is younger than
  `STALE_S`: refused (`--break-lock` takes a foreign host's);
- stale: its holder is gone (a dead pid of this host, or no heartbeat for `STALE_S`): taken over at once;
- unreadable (not a lock record: an older lcsac, a hand-made file, a damaged disk): taken over once older
  than `UNREADABLE_S`, refused until then.
A takeover is decided once: the taker creates `.lock.takeover-<id>.<n>` (the same publish-by-link) for the
lock it found, and removes that lock only if it is still there; a release removes its lock under the same
claim. While held, a heartbeat thread checks that the lock is still this process's and touches it every
`HEARTBEAT_S`; every write of a run calls `check()`, which raises `LockLost` once it is not.
A process may take a lock it already holds again (the trainer inside `lcsac train`, for example).
"""

from __future__ import annotations

import contextlib
import json
import os
import random
import socket
import sys
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

LOCK_FILE = ".lock"
HEARTBEAT_S = 30.0
STALE_S = 300.0  # a foreign host's lock with no heartbeat for this long is stale
UNREADABLE_S = 3 * HEARTBEAT_S  # an unreadable lock this old is taken over (a live lcsac never leaves one)
CLAIM_STALE_S = 30.0  # a takeover takes milliseconds: a foreign claim this old was left by a killed taker
CONTENTION_S = 10.0  # how long takers may keep getting in each other's way before one gives up

_FAULT: Callable[[str], None] | None = None  # tests: called at each step of taking the lock (to kill there)


class LockError(RuntimeError):
    """The directory is held by another live writer (or cannot be locked); the message names it."""


class LockLost(LockError):
    """This process held the lock, and another has taken it: nothing more may be written."""


def _fault(point: str) -> None:
    if _FAULT is not None:
        _FAULT(point)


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


@dataclass(frozen=True)
class Found:
    """What is at a lock's path: kind is free, live, stale or unreadable; `ident` names this very file
    (its token, or for an unreadable file its inode and mtime) so that a taker removes nothing else."""
    kind: str
    holder: dict | None = None
    age_s: float = 0.0  # since the last heartbeat
    ident: str = ""
    stopping: bool = False  # its holder is a grid worker finishing its run on the way out

    def message(self, directory: Path) -> str:
        if self.kind == "unreadable":
            return (f"{directory}: {LOCK_FILE} is not a lock record ({self.age_s:.0f} s old): a writer killed "
                    f"while taking it, or an older lcsac; it is taken over once older than {UNREADABLE_S:.0f} s")
        return f"{directory}: in use by {describe(self.holder or {})}" + (" (stopping)" if self.stopping else "")


def inspect(path: Path) -> Found:
    """The lock file at `path` (a directory's `.lock`), read in one go so that its identity and contents agree."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return Found("free")
    try:
        st, raw = os.fstat(fd), os.read(fd, 1 << 16)
    finally:
        os.close(fd)
    age = max(0.0, time.time() - st.st_mtime)
    try:
        holder = json.loads(raw)
        ok = isinstance(holder, dict) and isinstance(holder.get("token"), str)
    except ValueError:
        ok = False
    if not ok:
        return Found("unreadable", None, age, f"ino{st.st_ino}-{st.st_mtime_ns}")
    holder["heartbeat_age_s"] = age
    stopping = path.with_name(f"{path.name}.stopping-{holder['token']}").exists()
    return Found("live" if holder_is_live(holder) else "stale", holder, age, holder["token"], stopping)


def read_holder(directory: str | Path) -> dict | None:
    """The lock's holder as recorded ({host, pid, since, ...}, plus `heartbeat_age_s`), or None."""
    return inspect(Path(directory) / LOCK_FILE).holder


def holder_is_live(holder: dict) -> bool:
    """A holder on this host whose process exists, or on another host with a recent heartbeat."""
    if holder.get("host") == socket.gethostname():
        return _alive(int(holder.get("pid", -1)), holder.get("started"))
    return holder.get("heartbeat_age_s", 0.0) < STALE_S


def describe(holder: dict) -> str:
    since = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(holder.get("since", 0)))
    return f"pid {holder.get('pid')} on {holder.get('host')} since {since}"


def _record(token: str) -> bytes:
    return json.dumps({"host": socket.gethostname(), "pid": os.getpid(), "started": _start_time(os.getpid()),
                       "since": time.time(), "token": token}).encode()


def _publish(path: Path, data: bytes, keep_open: bool = False) -> int | None:
    """Create `path` holding `data`, whole or not at all: written to a temporary file, fsynced, then
    linked (which fails if `path` exists). Returns a read descriptor of the new file with `keep_open`,
    else -1; None where `path` exists."""
    tmp = path.with_name(f"{path.name}.{uuid.uuid4().hex}.tmp")
    _fault("create")
    fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_RDWR, 0o644)
    try:
        _fault("created")
        os.write(fd, data)
        os.fsync(fd)
        _fault("written")
        try:
            os.link(tmp, path)
        except FileExistsError:
            return None
        _fault("linked")
        return os.dup(fd) if keep_open else -1
    finally:
        os.close(fd)
        tmp.unlink(missing_ok=True)


_HELD: dict[Path, DirectoryLock] = {}  # locks this process holds, for re-entry


class DirectoryLock:
    """An exclusive lock on `directory` (created if missing); use as a context manager or acquire/release.
    `name` is the lock file's name in it (a checkpoint directory of its own is locked by a file beside it)."""

    def __init__(self, directory: str | Path, break_lock: bool = False, name: str = LOCK_FILE) -> None:
        self.directory = Path(directory).resolve()
        self.path = self.directory / name
        self.break_lock = break_lock
        self.token = uuid.uuid4().hex
        self._depth = 0
        self._made = False
        self._fd: int | None = None  # our lock file's inode, kept open: the heartbeat touches it, not a path
        self._lost: str | None = None
        self._entered: DirectoryLock | None = None  # what __enter__ acquired (this lock, or the one held)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def acquire(self) -> DirectoryLock:
        held = _HELD.get(self.path)
        if held is not None and held._owned():
            held._depth += 1
            return held
        self._made = not self.directory.exists()  # removed again at release if nothing else was written
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            self._take()
        except OSError as e:
            raise LockError(f"{self.directory}: cannot write there ({e.strerror or e})") from None
        self._depth = 1
        _HELD[self.path] = self
        self._sweep()
        self._thread = threading.Thread(target=self._heartbeat, daemon=True, name="lcsac-lock-heartbeat")
        self._thread.start()
        return self

    def release(self) -> None:
        self._depth -= 1
        if self._depth > 0:
            return
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10)  # it must not touch the descriptor once closed (or reused)
        _HELD.pop(self.path, None)
        with contextlib.suppress(OSError):
            if self._owned():
                claim = self._claim(self.token)  # none: a taker is removing it for us
                if claim is not None:
                    try:
                        if self._owned():
                            self.path.unlink()
                    finally:
                        claim.unlink(missing_ok=True)
        self._stopping_file().unlink(missing_ok=True)
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        if self._made:
            with contextlib.suppress(OSError):  # not empty: the run wrote its files
                self.directory.rmdir()

    def __enter__(self) -> DirectoryLock:
        self._entered = self.acquire()  # this lock, or the one this process already holds (re-entry)
        return self._entered

    def __exit__(self, *exc) -> None:
        self._entered.release()

    def check(self) -> None:
        """Raise `LockLost` unless this process still holds the lock; every write of a run calls it first."""
        try:
            owned = self._lost is None and self._owned()
        except OSError:
            owned = True  # cannot tell now (a transient error): the heartbeat decides
        if not owned:
            now = inspect(self.path)
            who = f"{describe(now.holder)} holds it now" if now.holder else "the lock file is gone"
            raise LockLost(f"{self.directory}: this process lost its lock ({self._lost or who}); it stops "
                           "before writing anything more there")

    def mark_stopping(self) -> None:
        """Tell readers that the holder is on its way out (a grid worker whose runner is gone)."""
        with contextlib.suppress(OSError):
            self._stopping_file().touch()

    # ------------------------------------------------------------------ internals
    def _take(self) -> None:
        deadline = time.monotonic() + CONTENTION_S
        while True:
            fd = _publish(self.path, _record(self.token), keep_open=True)
            if fd is not None:
                self._fd = fd
                return
            found = inspect(self.path)
            foreign = found.holder is not None and found.holder.get("host") != socket.gethostname()
            if found.kind == "live" and not (self.break_lock and foreign):
                hint = " (if that host is gone, --break-lock removes the lock)" if foreign else ""
                raise LockError(found.message(self.directory) + hint)
            if found.kind == "unreadable" and found.age_s < UNREADABLE_S and not self.break_lock:
                raise LockError(found.message(self.directory) + " (--break-lock takes it now)")
            if found.kind != "free" and not self._take_over(found) and time.monotonic() > deadline:
                raise LockError(f"{self.directory}: could not take {LOCK_FILE} (other processes keep taking "
                                "it over)")
            time.sleep(random.uniform(0.001, 0.01))

    def _take_over(self, found: Found) -> bool:
        """Remove the stale or unreadable lock `found`, if this process wins the claim on it; False where
        another taker holds the claim (it removes it)."""
        claim = self._claim(found.ident)
        if claim is None:
            return False
        try:
            if inspect(self.path).ident == found.ident:  # still the one judged: only the claim's owner removes it
                _fault("claimed")
                self.path.unlink()
                _fault("removed")
        finally:
            claim.unlink(missing_ok=True)
        return True

    def _claim(self, ident: str) -> Path | None:
        """The exclusive right to remove the lock named `ident`: the first to publish its claim file. A
        claim whose owner died is passed over (the next generation's name is tried), so none blocks for good;
        None while another taker's claim is live (it removes the lock)."""
        for generation in range(16):
            claim = self.path.with_name(f"{self.path.name}.takeover-{ident}.{generation}")
            if _publish(claim, _record(self.token)) is not None:
                return claim
            other = inspect(claim)
            mine = other.holder is not None and other.holder.get("host") == socket.gethostname()
            if other.kind == "free" or (other.kind == "live" if mine else other.age_s < CLAIM_STALE_S):
                return None
        return None

    def _owned(self) -> bool:
        """The lock's path still names our file (OSError other than its absence: cannot tell)."""
        if self._fd is None or self._lost is not None:
            return False
        try:
            st = os.stat(self.path)
        except FileNotFoundError:
            return False
        mine = os.fstat(self._fd)
        return (st.st_ino, st.st_dev) == (mine.st_ino, mine.st_dev)

    def _stopping_file(self) -> Path:
        return self.path.with_name(f"{self.path.name}.stopping-{self.token}")

    def _sweep(self) -> None:
        """Remove what killed takers left beside the lock: temporary files and claims, once old."""
        for leftover in self.directory.glob(f"{self.path.name}.*"):
            with contextlib.suppress(OSError):
                if self.token not in leftover.name and time.time() - leftover.stat().st_mtime > CLAIM_STALE_S:
                    leftover.unlink()

    def _heartbeat(self) -> None:
        warned = False
        while not self._stop.wait(HEARTBEAT_S):
            try:
                if not self._owned():
                    now = inspect(self.path)
                    self._lost = f"{describe(now.holder)} holds it now" if now.holder else "the lock file is gone"
                    print(f"lcsac: {self.directory}: lost its lock ({self._lost}); nothing more is written "
                          "there", file=sys.stderr, flush=True)
                    return
                os.utime(self._fd)  # our own file, whatever the path names now
            except OSError as e:  # a transient error (NFS, a full disk): keep trying
                if not warned:
                    warned = True
                    print(f"lcsac: {self.directory}: the lock's heartbeat failed ({e}); retrying",
                          file=sys.stderr, flush=True)


def hold(directory: str | Path, break_lock: bool = False) -> DirectoryLock:
    """`with hold(run_dir): ...`: the exclusive lock on a run or results directory."""
    return DirectoryLock(directory, break_lock)


def held(directory: str | Path) -> DirectoryLock | None:
    """The lock this process holds on `directory`, if it holds one."""
    lock = _HELD.get(Path(directory).resolve() / LOCK_FILE)
    return lock if lock is not None and lock._owned() else None


def held_locks() -> list[DirectoryLock]:
    """Every lock this process holds (a grid worker marks them stopping on its way out)."""
    return list(_HELD.values())
