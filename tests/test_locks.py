"""One writer per run directory, one runner per results directory, and grids that outlive a failing run."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from lcsac import Trainer
from lcsac.cli import main
from lcsac.experiments import grid as experiments
from lcsac.experiments import grid_state
from lcsac.training import lock
from lcsac.training.lock import LOCK_FILE, DirectoryLock, LockError

CLI = [sys.executable, "-m", "lcsac.cli"]
SMALL = ["--set", "hidden_sizes=[16,16]", "--set", "encoder_hidden=8", "--set", "update_start=200",
         "--set", "context_update_every=250", "--set", "eval_every=500", "--set", "eval_episodes=2",
         "--set", "batch_size=16", "--set", "buffer_size=5000",
         "--set", "threads=1", "--set", "context_warmup_updates=10"]
GRID_BASE = {"hidden_sizes": [16, 16], "encoder_hidden": 8, "update_start": 200, "batch_size": 16,
             "buffer_size": 5000, "eval_episodes": 2, "context_warmup_updates": 10,
             "checkpoint_every": 250}


def write_lock(directory: Path, **fields) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    record = {"host": socket.gethostname(), "pid": os.getpid(), "since": time.time(), "token": "x", **fields}
    (directory / LOCK_FILE).write_text(json.dumps(record))


def dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


@pytest.mark.slow
def test_a_second_writer_exits_2_naming_the_first_and_writes_nothing(tmp_path):
    run = tmp_path / "run"
    first = subprocess.Popen([*CLI, "train", "--algo", "sac", "--steps", "100000", *SMALL, "--out", str(run)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not (run / "eval.csv").exists() and time.time() < deadline:
        time.sleep(0.02)
    for argv in (["--resume", str(run), "--steps", "200000"], ["--out", str(run), "--force", "--algo", "sac"]):
        second = subprocess.run([*CLI, "train", *argv], capture_output=True, text=True, timeout=120)
        assert second.returncode == 2, second.stderr
        assert f"in use by pid {first.pid} on {socket.gethostname()}" in second.stderr
        assert second.stderr.count("\n") == 1  # one line
        assert first.poll() is None, "the first writer finished before the second was tried"
    assert (run / "config.yaml").exists()  # --force removed nothing
    first.send_signal(signal.SIGTERM)  # the first stops at its next episode end with a checkpoint
    assert first.wait(timeout=120) == 130, first.stderr.read()
    steps = [int(line.split(",")[0]) for line in (run / "eval.csv").read_text().splitlines()[1:]]
    assert steps == sorted(set(steps))  # one writer: no step twice
    assert not (run / LOCK_FILE).exists()  # released at the end
    with DirectoryLock(run):  # free again
        pass


def test_a_stale_lock_of_a_dead_pid_is_taken_over_and_a_live_one_is_not(tmp_path):
    write_lock(tmp_path / "a", pid=dead_pid())
    with DirectoryLock(tmp_path / "a"):
        assert json.loads((tmp_path / "a" / LOCK_FILE).read_text())["pid"] == os.getpid()
    assert not (tmp_path / "a" / LOCK_FILE).exists()

    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        write_lock(tmp_path / "b", pid=sleeper.pid, started=lock._start_time(sleeper.pid))
        with pytest.raises(LockError, match=f"in use by pid {sleeper.pid}"):
            DirectoryLock(tmp_path / "b").acquire()
        with pytest.raises(LockError):  # --break-lock never takes a live local holder's lock
            DirectoryLock(tmp_path / "b", break_lock=True).acquire()
    finally:
        sleeper.kill()
        sleeper.wait()
    with DirectoryLock(tmp_path / "b"):  # now dead: taken over
        pass


def test_a_lock_from_another_host_needs_a_stale_heartbeat_or_break_lock(tmp_path):
    write_lock(tmp_path, host="elsewhere", pid=1)
    with pytest.raises(LockError, match="elsewhere.*--break-lock"):
        DirectoryLock(tmp_path).acquire()
    with DirectoryLock(tmp_path, break_lock=True):
        pass
    write_lock(tmp_path, host="elsewhere", pid=1)
    old = time.time() - lock.STALE_S - 10
    os.utime(tmp_path / LOCK_FILE, (old, old))
    with DirectoryLock(tmp_path):  # no heartbeat for longer than STALE_S: taken over
        pass


def test_the_lock_is_reentrant_within_a_process_and_learn_takes_it(tiny, tmp_path):
    with lock.hold(tmp_path / "run"):
        model = Trainer(tiny(algo="sac", steps=300))
        model.learn(out=tmp_path / "run")  # the same process: allowed
        assert (tmp_path / "run" / LOCK_FILE).exists()  # still held by the outer `with`
    assert not (tmp_path / "run" / LOCK_FILE).exists()
    write_lock(tmp_path / "other", pid=os.getppid(), started=lock._start_time(os.getppid()))
    with pytest.raises(LockError):
        Trainer(tiny(algo="sac", steps=10)).learn(out=tmp_path / "other")
    assert not (tmp_path / "other" / "eval.csv").exists()


def grid(tmp_path: Path, steps: int = 400) -> Path:
    spec = {"name": "failing", "steps": steps, "eval_every": 200, "seeds": 1, "base": GRID_BASE,
            "envs": ["lcsac/PointGoal-v0"],
            "variants": {"SAC": {"algo": "sac"}, "LC-SAC": {"algo": "lcsac"}, "bad": {"algo": "sac", "lr": 1.0e30}}}
    path = tmp_path / "grid.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["local", "ray"])
def test_a_failing_run_does_not_stop_the_grid_and_a_rerun_retries_only_it(backend, tmp_path, capsys):
    if backend == "ray":
        pytest.importorskip("ray")
    out = tmp_path / "results"
    args = ["run", str(grid(tmp_path)), "--out", str(out), "--workers", "2", "--backend", backend]
    assert main(args) == 1
    captured = capsys.readouterr()
    assert "lcsac_PointGoal-v0/bad/seed0 failed: TrainingError: step" in captured.err
    assert "non-finite" in captured.err
    assert json.loads(captured.out.splitlines()[-1])["failed"] == 1
    env = out / "lcsac_PointGoal-v0"
    for good in ("SAC", "LC-SAC"):
        assert json.loads((env / good / "seed0" / "checkpoint" / "meta.json").read_text())["complete"]
    failed = json.loads((env / "bad" / "seed0" / "failed.json").read_text())
    assert failed["error"].startswith("TrainingError: step")

    assert main(args) == 1  # again: the two complete runs are skipped, the failed one is retried (and fails)
    counts = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert counts["skipped"] == 2 and counts["failed"] == 1 and counts["trained"] == 0

    assert main(["summarize", str(out)]) == 0
    captured = capsys.readouterr()
    assert "leaving out lcsac_PointGoal-v0/bad/seed0: it failed" in captured.err
    assert "| bad |" not in captured.out and "| SAC |" in captured.out


def test_a_second_runner_on_a_results_directory_is_refused(tmp_path, capsys):
    out = tmp_path / "results"
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        write_lock(out, pid=sleeper.pid, started=lock._start_time(sleeper.pid))
        assert main(["run", str(grid(tmp_path)), "--out", str(out)]) == 2
        assert f"in use by pid {sleeper.pid}" in capsys.readouterr().err
        assert not (out / "experiment.yaml").exists()
    finally:
        sleeper.kill()
        sleeper.wait()


def test_status_of_a_results_directory(tiny, tmp_path, capsys):
    env = tmp_path / "env"
    Trainer(tiny(algo="sac", steps=200)).learn(out=env / "complete" / "seed0")
    partial = Trainer(tiny(algo="sac", steps=400, checkpoint_every=100))
    partial._stop.set()  # as Ctrl-C does: stop at the first episode end, with a checkpoint
    partial.learn(out=env / "partial" / "seed0")
    assert partial.interrupted
    from lcsac.experiments.grid_state import record_failure
    Trainer(tiny(algo="sac", steps=100)).learn(out=env / "failed" / "seed0")
    meta = env / "failed" / "seed0" / "checkpoint" / "meta.json"
    meta.write_text(json.dumps({**json.loads(meta.read_text()), "complete": False}))
    record_failure(env / "failed" / "seed0", RuntimeError("it broke\nTrainingError: step 7: non-finite loss_q"))
    (env / "running" / "seed0").mkdir(parents=True)
    (env / "running" / "seed0" / "config.yaml").write_text("algo: sac\nsteps: 10000\n")
    # steps_per_s is the step over the training seconds: 10 s at step 1000, 40 s at 2000 (a slower stretch)
    (env / "running" / "seed0" / "train.csv").write_text("step,loss_q,steps_per_s\n1000,,100\n2000,0.5,50\n")
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        write_lock(env / "running" / "seed0", pid=sleeper.pid, started=lock._start_time(sleeper.pid))
        assert main(["status", str(tmp_path), "--json"]) == 0
        rows = {r["run"]: r for r in map(json.loads, capsys.readouterr().out.splitlines())}
        assert main(["status", str(tmp_path)]) == 0
        table = capsys.readouterr().out
    finally:
        sleeper.kill()
        sleeper.wait()
    assert rows["env/complete/seed0"]["state"] == "complete" and rows["env/complete/seed0"]["step"] == 200
    assert rows["env/partial/seed0"] == {"run": "env/partial/seed0", "step": 50, "state": "partial"}
    assert rows["env/failed/seed0"]["state"] == "failed"
    assert rows["env/failed/seed0"]["error"] == "TrainingError: step 7: non-finite loss_q"
    assert rows["env/running/seed0"]["state"] == "running"
    assert f"pid {sleeper.pid}" in rows["env/running/seed0"]["holder"]
    # the rate of the last stretch, 1000 steps in 30 s, not the run's mean (50/s): 8000 steps left take 240 s
    assert {k: rows["env/running/seed0"][k] for k in ("logged_step", "steps", "steps_per_s", "eta_s")} == {
        "logged_step": 2000, "steps": 10000, "steps_per_s": 33.33, "eta_s": 240}
    assert len(table.splitlines()) == 4 and "checkpoint at step 50" in table
    assert "step 2,000 of 10,000, 33 steps/s lately, about 4 min left" in table


def test_a_grid_worker_waits_out_a_foreign_hosts_lock_until_its_heartbeat_is_stale(tmp_path, monkeypatch):
    """A Ray task retried on another node after its node died finds that node's lock: it waits for the
    heartbeat to go stale and takes the run over, instead of giving up on it."""

    run = tmp_path / "run"
    write_lock(run, host="dead-node", pid=1)
    monkeypatch.setattr(lock, "STALE_S", 0.6)
    monkeypatch.setattr(lock, "HEARTBEAT_S", 0.2)
    config = {**GRID_BASE, "algo": "sac", "steps": 60, "update_start": 1000, "eval_every": 60}
    began = time.monotonic()
    assert experiments.run_one(str(run), config, threads=1) == "trained"
    assert time.monotonic() - began >= 0.4  # it waited for the heartbeat to age
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:  # a live holder on this host: busy at once, nothing written
        write_lock(tmp_path / "other", pid=sleeper.pid, started=lock._start_time(sleeper.pid))
        assert experiments.run_one(str(tmp_path / "other"), config, threads=1).startswith("busy: ")
        assert not (tmp_path / "other" / "eval.csv").exists()
    finally:
        sleeper.kill()
        sleeper.wait()


def start_sac_grid(tmp_path, name: str, seeds: int, steps: int, eval_every: int, base: dict,
                   **popen) -> tuple[subprocess.Popen, list[str], Path, Path]:
    """`lcsac run` of a one-worker SAC grid on PointGoal, started in the background; returns once its first
    run has a checkpoint: (runner, the command, results dir, that run's dir)."""
    out = tmp_path / "results"
    spec = {"name": name, "steps": steps, "eval_every": eval_every, "seeds": seeds, "base": base,
            "envs": ["lcsac/PointGoal-v0"], "variants": {"SAC": {"algo": "sac"}}}
    (tmp_path / "grid.yaml").write_text(yaml.safe_dump(spec))
    args = [*CLI, "run", str(tmp_path / "grid.yaml"), "--out", str(out), "--workers", "1"]
    runner = subprocess.Popen(args, **popen)
    run = out / "lcsac_PointGoal-v0" / "SAC" / "seed0"
    deadline = time.time() + 120
    while time.time() < deadline and not (run / "checkpoint" / "meta.json").exists():
        time.sleep(0.05)
    return runner, args, out, run


@pytest.mark.slow
def test_a_killed_grid_worker_is_reported_and_the_rerun_resumes_it(tmp_path):
    """SIGKILL the worker that holds a run's lock: the runner says which run was lost and exits 1 instead
    of a traceback; run again, the run resumes (the dead worker's lock is taken over)."""
    runner, args, _, run = start_sac_grid(tmp_path, "killed", 1, 3000, 1000, {**GRID_BASE, "checkpoint_every": 500},
                                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    holder = lock.read_holder(run)
    assert holder is not None and holder["pid"] != runner.pid  # the worker holds the run, the runner the grid
    os.kill(holder["pid"], signal.SIGKILL)
    _, err = runner.communicate(timeout=120)
    assert runner.returncode == 1, err
    assert "lcsac_PointGoal-v0/SAC/seed0 failed: busy: its worker process died" in err
    assert "Traceback" not in err
    again = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout.splitlines()[-1])["resumed"] == 1


@pytest.mark.slow
def test_ctrl_c_stops_the_grid_with_checkpoints_and_the_rerun_resumes(tmp_path):
    """SIGINT to the runner (the terminal's Ctrl-C reaches it alone: workers leave its process group): runs
    not started are cancelled, the run in progress checkpoints at an episode end, exit 130; run again,
    everything completes. The runner starts with SIGINT ignored, as a script's background job (`nohup lcsac
    run ... &`) inherits it: `kill -INT` stops it all the same, as it stops `lcsac train`."""
    def as_a_background_job() -> None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    runner, args, out, first = start_sac_grid(tmp_path, "stopped", 3, 1000, 500, GRID_BASE,
                                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                              preexec_fn=as_a_background_job)
    worker = lock.read_holder(first)["pid"]
    runner.send_signal(signal.SIGINT)
    outs, err = runner.communicate(timeout=120)
    assert runner.returncode == 130, err
    assert "grid stopped: 3 runs not finished" in err and "Traceback" not in err
    assert json.loads(outs.splitlines()[-1])["stopped"] == 3
    states = {row["run"]: row["state"] for row in grid_state.grid_status(out)}
    assert states == {"lcsac_PointGoal-v0/SAC/seed0": "partial"}  # the others never started
    with pytest.raises(ProcessLookupError):  # the worker is gone with the runner
        os.kill(worker, 0)
    again = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    counts = json.loads(again.stdout.splitlines()[-1])
    assert (counts["resumed"], counts["trained"]) == (1, 2)


def test_a_grid_worker_whose_runner_was_killed_checkpoints_and_exits(tmp_path):
    """SIGKILL the runner mid-run: its worker notices, stops its run at an episode end with a checkpoint,
    releases the lock and exits (instead of idling forever); the rerun resumes the run."""
    runner, _, _, run = start_sac_grid(tmp_path, "orphan", 1, 100000, 500, GRID_BASE,
                                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker, first = lock.read_holder(run)["pid"], grid_state.run_status(run)["step"]
    runner.kill()
    runner.wait()

    def alive() -> bool:  # a zombie (nobody may reap an orphan here) counts as gone
        try:
            return Path(f"/proc/{worker}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
        except OSError:
            return False

    deadline = time.time() + 60
    while time.time() < deadline and alive():
        time.sleep(0.2)
    assert not alive(), "the orphaned worker is still alive"
    assert not (run / ".lock").exists()  # released, not left behind by a dead process
    assert grid_state.status(run) == "partial"
    assert grid_state.run_status(run)["step"] > first  # checkpointed again on its way out


@pytest.mark.slow
def test_a_killed_grid_run_again_at_once_waits_for_its_orphans_and_nothing_fails(tmp_path):
    """The runner and its process group SIGKILLed mid-grid (4 runs, 2 workers): the orphaned workers start
    no further run, checkpoint theirs (their locks marked stopping) and exit; the grid run again at once
    waits for them instead of recording a failure, and completes every run, each written by one process
    at a time."""
    out = tmp_path / "results"
    spec = {"name": "orphans", "steps": 3000, "eval_every": 250, "seeds": 2, "base": GRID_BASE,
            "envs": ["lcsac/PointGoal-v0"], "variants": {"SAC": {"algo": "sac"}, "SAC2": {"algo": "sac"}}}
    (tmp_path / "grid.yaml").write_text(yaml.safe_dump(spec))
    args = [*CLI, "run", str(tmp_path / "grid.yaml"), "--out", str(out), "--workers", "2"]
    runner = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)

    def rows() -> int:
        return sum(len(p.read_text().splitlines()) - 1 for p in out.rglob("eval.csv"))

    deadline = time.time() + 120
    while time.time() < deadline and rows() < 10:
        time.sleep(0.05)
    orphans = [h["pid"] for p in out.glob("*/*/seed*") if (h := lock.read_holder(p))]
    assert len(orphans) == 2, orphans
    os.killpg(runner.pid, signal.SIGKILL)
    runner.wait()
    again = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    counts = json.loads(again.stdout.splitlines()[-1])
    assert (counts["failed"], counts["busy"], counts["resumed"], counts["trained"]) == (0, 0, 2, 2), again.stderr
    assert [row["state"] for row in grid_state.grid_status(out)] == ["complete"] * 4
    for path in out.rglob("eval.csv"):
        steps = [int(line.split(",")[0]) for line in path.read_text().splitlines()[1:]]
        assert steps == list(range(0, 3001, 250)), path  # no row twice, none missing
    for pid in orphans:
        stat = Path(f"/proc/{pid}/stat")
        assert not stat.exists() or stat.read_text().rsplit(")", 1)[1].split()[0] == "Z"


def test_a_run_held_by_a_stopping_worker_is_waited_for_then_trained(tiny, tmp_path, capsys):
    """What a rerun's worker does with a run whose lock an orphaned worker holds, marked stopping: it says
    so and waits (rather than recording it busy), then trains the run once the lock is released."""
    run = tmp_path / "run"
    ready_r, ready_w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the orphan: holds the lock, says it is stopping, lets go after a second
        held = DirectoryLock(run).acquire()
        held.mark_stopping()
        os.write(ready_w, b"x")
        time.sleep(1.0)
        held.release()
        os._exit(0)
    os.read(ready_r, 1)
    assert grid_state.run_status(run)["holder"].endswith(", stopping")
    started = time.monotonic()
    assert experiments.run_one(str(run), tiny(algo="sac", steps=300).to_dict(), 1) == "trained"
    assert time.monotonic() - started > 0.5
    os.waitpid(pid, 0)
    assert "a worker of a stopped grid that checkpoints on its way out; waiting for it" in capsys.readouterr().out
