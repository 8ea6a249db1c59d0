"""The state of a run directory on disk, as the grid runner and `lcsac status` read it: complete, partial
(a checkpoint to resume from), new; failed (its `failed.json`), running (a live lock), made with another
configuration than the grid's, or for fewer steps than it asks."""

from __future__ import annotations

import json
import socket
import time
import traceback
from pathlib import Path

import yaml

from lcsac import atomic
from lcsac.config import Config
from lcsac.experiments.plotting import read_eval
from lcsac.training import lock
from lcsac.training import run_dir as run_files


def checkpoint_meta(run_dir: Path) -> dict | None:
    from lcsac.training import checkpoint

    found = checkpoint.find(run_dir / run_files.CHECKPOINT)
    return None if found is None else json.loads((found / run_files.META).read_text())


def status(run_dir: Path) -> str:
    """'complete', 'partial' (a checkpoint to resume from) or 'new' (a failed run counts by its checkpoint)."""
    return state_of(checkpoint_meta(run_dir))


def state_of(meta: dict | None) -> str:
    """`status` of a run from its checkpoint's meta.json (None: no checkpoint)."""
    return "new" if meta is None else "complete" if meta.get("complete") else "partial"


def shorter(meta: dict | None, config: Config) -> bool:
    """Made for fewer steps than the grid's: resumed to them (a complete run as `train --resume --steps`)."""
    return meta is not None and int(meta["config"]["steps"]) < config.steps


def run_status(run_dir: Path) -> dict:
    """What `lcsac status` prints of one run: state (complete, partial, failed, running, new), the last
    checkpointed step, the error of a failed run, the lock's holder and `progress` of a running one, and
    `lock`: what to do about a lock that no live process holds (stale, or unreadable)."""
    meta = checkpoint_meta(run_dir)
    state = state_of(meta)
    row: dict = {"step": None if meta is None else meta.get("step")}
    found = lock.inspect(run_dir / lock.LOCK_FILE)
    failed = run_dir / run_files.FAILED
    if found.kind == "live":
        row.update(state="running", holder=lock.describe(found.holder) + (", stopping" if found.stopping else ""),
                   **progress(run_dir))
    elif state != "complete" and failed.exists():
        row.update(state="failed", error=json.loads(failed.read_text()).get("error", "?"))
    else:
        row["state"] = state
    if found.kind == "stale":
        row["lock"] = (f"stale lock of {lock.describe(found.holder)} (gone): the next writer takes it over")
    elif found.kind == "unreadable":
        wait = max(0.0, lock.UNREADABLE_S - found.age_s)
        row["lock"] = (f"unreadable lock ({found.age_s:.0f} s old): "
                       + (f"the next writer takes it over in {wait:.0f} s" if wait else
                          "the next writer takes it over") + "; --break-lock takes it now")
    return row


def progress(run_dir: Path, rows: int = 10) -> dict:
    """How far a run that trains has got: its last logged step (train.csv) against its `steps`, the rate over
    its last `rows` log rows (steps per training second; the first steps, before learning starts, are
    far faster than the rest) and the seconds left at that rate. Empty before its second row."""
    try:
        steps = int(yaml.safe_load((run_dir / run_files.CONFIG).read_text())["steps"])
        logged, rates = read_eval(run_dir / run_files.TRAIN, "steps_per_s")
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
        return {}
    if len(logged) < 2:
        return {}
    k = max(len(logged) - rows - 1, 0)
    first, last = int(logged[k]), int(logged[-1])
    wall = last / float(rates[-1]) - first / float(rates[k])  # steps_per_s: the step over the training seconds
    if last <= first or wall <= 0:
        return {}
    rate = (last - first) / wall
    return {"logged_step": last, "steps": steps, "steps_per_s": round(rate, 2),
            "eta_s": round(max(steps - last, 0) / rate)}


def grid_status(directory: Path) -> list[dict]:
    """`run_status` of the run `directory` is, or of every run below it (by path)."""
    runs = [directory] if (directory / run_files.CONFIG).exists() else sorted(
        p.parent for p in directory.rglob(run_files.CONFIG) if p.parent != directory)
    return [{"run": str(r.relative_to(directory)) if r != directory else str(r), **run_status(r)} for r in runs]


def config_mismatch(meta: dict | None, config: Config) -> str | None:
    """Why the run whose checkpoint `meta` is is not the grid's run (its checkpoint was made with other
    fields: a default or the experiment file changed since), or None. Only steps, device and threads may
    differ."""
    from lcsac.training.trainer import config_changes

    if meta is None:
        return None
    changes = config_changes(Config.from_dict(meta["config"]), config)
    if not changes:
        return None
    differ = "; ".join(f"{k}: run {v!r}, grid {x!r}" for k, (v, x) in changes.items())
    return (f"the run was made with another configuration than the grid's ({differ}): a default or "
            f"the experiment file changed since; move the run directory away, or name the variant anew")


def record_failure(run_dir: Path, error: BaseException) -> None:
    """`failed.json`: the error's last line (what the runner prints), the traceback's end, when and where."""
    text = f"{type(error).__name__}: {error}".strip().splitlines()[-1]
    trace = "".join(traceback.format_exception(type(error), error, error.__traceback__))[-4000:]
    run_dir.mkdir(parents=True, exist_ok=True)
    atomic.write_text(run_dir / run_files.FAILED, json.dumps({"error": text, "traceback": trace, "time": time.time(),
                                                             "host": socket.gethostname()}, indent=1))
