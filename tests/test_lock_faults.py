"""The run lock under races and faults: unreadable locks, writers killed while taking it, many contenders,
a heartbeat that errs or finds its lock taken, and the writers that must hold it."""

import json
import os
import signal
import socket
import time
from pathlib import Path

import pytest

from lcsac.training import lock
from lcsac.training.lock import LOCK_FILE, DirectoryLock, LockError, LockLost


def age(path: Path, seconds: float) -> None:
    old = time.time() - seconds
    os.utime(path, (old, old))


def dead_pid() -> int:
    pid = os.fork()
    if pid == 0:
        os._exit(0)
    os.waitpid(pid, 0)
    return pid


def stale_record(directory: Path) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    (directory / LOCK_FILE).write_text(json.dumps({"host": socket.gethostname(), "pid": dead_pid(),
                                                   "since": time.time(), "token": os.urandom(8).hex()}))


@pytest.mark.parametrize("content", [b"", b"\x00garbage{"])
def test_an_unreadable_lock_is_taken_over_once_older_than_the_stated_age(tmp_path, content):
    (tmp_path / LOCK_FILE).write_bytes(content)
    with pytest.raises(LockError, match=rf"not a lock record \(0 s old\).*older than {lock.UNREADABLE_S:.0f} s"):
        DirectoryLock(tmp_path).acquire()
    age(tmp_path / LOCK_FILE, lock.UNREADABLE_S + 1)
    with DirectoryLock(tmp_path) as held:
        assert json.loads((tmp_path / LOCK_FILE).read_text())["token"] == held.token
    assert not (tmp_path / LOCK_FILE).exists()


def test_an_empty_lock_in_a_complete_run_no_longer_blocks_resume(tiny, tmp_path, capsys):
    from lcsac import Trainer
    from lcsac.cli import main

    run = tmp_path / "run"
    Trainer(tiny(algo="sac", steps=300)).learn(out=run)
    (run / LOCK_FILE).write_bytes(b"")
    assert main(["train", "--resume", str(run), "--steps", "400", "--quiet"]) == 2
    assert "not a lock record (0 s old)" in capsys.readouterr().err
    assert main(["status", str(run)]) == 0
    assert "unreadable" in capsys.readouterr().out
    age(run / LOCK_FILE, lock.UNREADABLE_S + 1)
    assert main(["train", "--resume", str(run), "--steps", "400", "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out.splitlines()[-1])["step"] == 400
    stale_record(run)  # a SIGKILLed writer's whole record: stale, not running
    assert main(["status", str(run)]) == 0
    line = capsys.readouterr().out
    assert " complete " in line and "stale lock of pid" in line and "the next writer takes it over" in line


def _killed_at(directory: Path, point: str, seed_stale: bool) -> None:
    """A child process that takes the lock and is SIGKILLed at `point` of doing so."""
    if seed_stale:
        stale_record(directory)
    pid = os.fork()
    if pid == 0:
        lock._FAULT = lambda at: os.kill(os.getpid(), signal.SIGKILL) if at == point else None
        try:
            DirectoryLock(directory).acquire()
        finally:
            os._exit(3)  # not killed: the point was never reached
    _, status = os.waitpid(pid, 0)
    assert os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL, f"{point}: not killed there"


@pytest.mark.parametrize("point,seed_stale", [("create", False), ("created", False), ("written", False),
                                              ("linked", False), ("claimed", True), ("removed", True)])
def test_a_writer_killed_at_any_point_of_taking_the_lock_leaves_it_takeable_at_once(tmp_path, point,
                                                                                    seed_stale):
    _killed_at(tmp_path, point, seed_stale)
    with DirectoryLock(tmp_path) as held:  # at once: no step leaves a half-written or live-looking lock
        assert lock.read_holder(tmp_path)["pid"] == os.getpid()
        held.check()
    _killed_at(tmp_path, point, seed_stale)  # again over what the first left behind


def _contend(directory: Path, log: Path, gate: int, release: Path) -> None:
    """A forked contender: waits at the gate, tries once; the holder logs its holding and keeps the lock
    until the parent says every contender has had its try."""
    os.read(gate, 1)
    try:
        taken = DirectoryLock(directory).acquire()
    except LockError:
        outcome = "refused"
    except BaseException as e:  # noqa: BLE001 - any other outcome fails the test
        outcome = f"error {type(e).__name__}: {e}"
    else:
        outcome = "held"
    with open(log, "a") as f:
        f.write(f"{outcome} {os.getpid()}\n")
    if outcome == "held":
        deadline = time.time() + 30
        while not release.exists() and time.time() < deadline:
            time.sleep(0.005)
        with open(log, "a") as f:
            f.write(f"released {os.getpid()}\n")
        taken.release()
    os._exit(0)


def test_twenty_contenders_on_a_stale_or_unreadable_lock_give_exactly_one_holder(tmp_path):
    contenders = 20
    for round_ in range(20):
        directory, log, release = tmp_path / f"r{round_}", tmp_path / f"r{round_}.log", tmp_path / f"r{round_}.go"
        if round_ % 2:
            directory.mkdir()
            (directory / LOCK_FILE).write_bytes(b"")
            age(directory / LOCK_FILE, lock.UNREADABLE_S + 1)
        else:
            stale_record(directory)
        gate_r, gate_w = os.pipe()
        pids = []
        for _ in range(contenders):
            pid = os.fork()
            if pid == 0:
                _contend(directory, log, gate_r, release)
            pids.append(pid)
        os.write(gate_w, b"x" * contenders)  # all at once
        deadline = time.time() + 30
        while time.time() < deadline and (not log.exists() or len(log.read_text().splitlines()) < contenders):
            time.sleep(0.005)
        release.touch()
        for pid in pids:
            os.waitpid(pid, 0)
        os.close(gate_r)
        os.close(gate_w)
        lines = log.read_text().split("\n")[:-1]
        outcomes = [line.split()[0] for line in lines]
        assert not [line for line in lines if line.startswith("error")], lines
        assert outcomes.count("held") == 1, f"round {round_}: {lines}"
        assert outcomes.count("refused") == contenders - 1, f"round {round_}: {lines}"
        assert outcomes[-1] == "released"  # nobody took it while it was held
        assert not (directory / LOCK_FILE).exists()


def test_the_heartbeat_survives_errors_and_stops_touching_a_lock_it_lost(tmp_path, monkeypatch, capfd):
    monkeypatch.setattr(lock, "HEARTBEAT_S", 0.02)
    real_utime, failures = os.utime, [2]

    def flaky(target, *args, **kwargs):
        if isinstance(target, int) and failures[0] > 0:
            failures[0] -= 1
            raise OSError(5, "Input/output error")
        return real_utime(target, *args, **kwargs)

    monkeypatch.setattr(os, "utime", flaky)
    held = DirectoryLock(tmp_path).acquire()
    age(tmp_path / LOCK_FILE, 100)
    time.sleep(0.3)
    assert failures == [0] and time.time() - (tmp_path / LOCK_FILE).stat().st_mtime < 1  # beats again
    assert capfd.readouterr().err.count("heartbeat failed") == 1  # said once
    held.check()

    (tmp_path / LOCK_FILE).unlink()  # another process takes the lock over (e.g. judged stale)
    (tmp_path / LOCK_FILE).write_text(json.dumps({"host": socket.gethostname(), "pid": os.getppid(),
                                                  "since": time.time(), "token": "theirs"}))
    age(tmp_path / LOCK_FILE, 100)
    time.sleep(0.3)
    assert time.time() - (tmp_path / LOCK_FILE).stat().st_mtime > 99  # theirs is never touched by us
    with pytest.raises(LockLost, match=f"lost its lock \\(pid {os.getppid()}"):
        held.check()
    held.release()
    assert json.loads((tmp_path / LOCK_FILE).read_text())["token"] == "theirs"  # release left theirs alone


def _take_from(run: Path) -> None:
    """What a process that took the run over does: its own lock in place of ours (or of none)."""
    (run / LOCK_FILE).unlink(missing_ok=True)
    (run / LOCK_FILE).write_text(json.dumps({"host": socket.gethostname(), "pid": os.getppid(),
                                             "since": time.time(), "token": "theirs"}))


def test_a_run_whose_lock_was_taken_stops_before_its_next_write(tiny, tmp_path, monkeypatch):
    from lcsac import Trainer
    from lcsac.experiments.grid_state import checkpoint_meta

    run, real = tmp_path / "run", Trainer._evaluate

    def taken_at_400(self, logger, bar):
        if self.step == 400:
            _take_from(run)
        real(self, logger, bar)

    monkeypatch.setattr(Trainer, "_evaluate", taken_at_400)
    model = Trainer(tiny(algo="sac", steps=800, eval_every=200, checkpoint_every=100))
    with pytest.raises(LockLost, match="lost its lock"):
        model.learn(out=run)
    steps = [int(line.split(",")[0]) for line in (run / "eval.csv").read_text().splitlines()[1:]]
    assert steps == [0, 200]  # the row of step 400 was not written
    assert checkpoint_meta(run)["step"] < 400  # nor any checkpoint after the lock was gone
    assert json.loads((run / LOCK_FILE).read_text())["token"] == "theirs"


def test_save_takes_the_lock_of_the_run_or_of_its_own_directory(tiny, tmp_path):
    from lcsac import Trainer
    from lcsac.config import ConfigError

    model = Trainer(tiny(algo="sac", steps=300))
    model.learn(out=tmp_path / "run")
    with pytest.raises(ConfigError, match="is a run directory"):
        model.save(tmp_path / "run")
    _take_from(tmp_path / "run")  # a live process (our parent) now writes the run
    os.utime(tmp_path / "run" / LOCK_FILE)
    with pytest.raises(LockError, match=f"in use by pid {os.getppid()}"):
        model.save(tmp_path / "run" / "checkpoint")
    model.save(tmp_path / "mine")  # a directory of its own: its lock lies beside it, and is gone after
    assert (tmp_path / "mine" / "meta.json").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine", "run"]
    assert Trainer.load(tmp_path / "run").step == 300


def test_commands_writing_into_a_run_take_its_lock_and_elsewhere_need_none(tiny, tmp_path, capsys):
    from lcsac import Trainer
    from lcsac.cli import main

    run = tmp_path / "run"
    Trainer(tiny(algo="lcsac", steps=300)).learn(out=run)
    _take_from(run)  # a live process (our parent) is training it
    os.utime(run / LOCK_FILE)
    for argv in (["eval", str(run), "--episodes", "2", "--out", str(run / "heldout.json")],
                 ["probe", str(run), "--episodes", "4"], ["rollout", str(run), "--episodes", "1"]):
        assert main(argv) == 2, argv
        assert f"in use by pid {os.getppid()}" in capsys.readouterr().err
    assert not {"heldout.json", "probe.json", "contexts.png", "rollout.png"} & {p.name for p in run.iterdir()}
    out = tmp_path / "elsewhere"
    out.mkdir()
    assert main(["eval", str(run), "--episodes", "2", "--out", str(out / "e.json")]) == 0
    assert main(["probe", str(run), "--episodes", "4", "--out", str(out / "contexts.png")]) == 0
    assert main(["rollout", str(run), "--episodes", "1", "--out", str(out / "r.png")]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["contexts.json", "contexts.png", "contexts.svg", "e.json",
                                                     "r.png"]
    assert json.loads((out / "contexts.json").read_text())["episodes"] == 4
    (run / LOCK_FILE).unlink()
    assert main(["probe", str(run), "--episodes", "4"]) == 0  # free: written into the run, under its lock
    assert (run / "probe.json").exists() and not (run / LOCK_FILE).exists()
