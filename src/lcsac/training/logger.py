"""What a run writes as it goes: `eval.csv`, `train.csv` and TensorBoard event files under `tb/`."""

from __future__ import annotations

import csv
import os
from collections.abc import Callable
from pathlib import Path

from lcsac.training.run_dir import EVAL, TENSORBOARD, TRAIN

EVAL_COLUMNS = ["step", "return_mean", "return_std", "success_mean", "probe_r2", "wall_s"]
HELD_OUT_COLUMNS = ["held_out_return_mean", "held_out_success_mean"]  # where the env has held-out tasks
# the metrics read off eval.csv (plots, summaries, tidy tables) -> their columns
METRICS = {"return": "return_mean", "success": "success_mean", "held_out_return": "held_out_return_mean",
           "held_out_success": "held_out_success_mean"}


class RunLogger:
    """Appends rows to the run's CSV files (flushed at once, so a crash loses nothing written).

    `guard` (the run lock's check) is called before each row: a process that lost the lock writes none.
    `keep_rows=(eval_rows, train_rows)` resumes: each file is cut back to that many data rows (the rows
    a checkpoint knows about) and continued, so no row is duplicated or missing.
    """

    def __init__(self, out: Path, train_columns: list[str], keep_rows: tuple[int, int] | None = None,
                 guard: Callable[[], None] | None = None, eval_columns: list[str] = EVAL_COLUMNS) -> None:
        from tensorboardX import SummaryWriter  # imported here: only runs with an output directory log

        self.train_columns = ["step", *train_columns]
        self.eval_columns = eval_columns
        keep_eval, keep_train = keep_rows if keep_rows is not None else (None, None)
        self._eval = self._open(out / EVAL, eval_columns, keep_eval)
        self._train = self._open(out / TRAIN, self.train_columns, keep_train)
        self.rows = list(keep_rows) if keep_rows is not None else [0, 0]
        self.guard = guard  # the run lock's check, before every row
        self.tb = SummaryWriter(logdir=str(out / TENSORBOARD))

    @staticmethod
    def _open(path: Path, columns: list[str], keep: int | None):
        if keep is None or not path.exists():
            handle = path.open("w", newline="")
            csv.writer(handle).writerow(columns)
        else:
            lines = path.read_bytes().splitlines(keepends=True)
            if lines[:1] != [(",".join(columns) + "\r\n").encode()] or len(lines) - 1 < keep:
                raise ValueError(f"{path}: does not hold the {keep} rows the checkpoint expects")
            os.truncate(path, sum(len(line) for line in lines[: keep + 1]))
            handle = path.open("a", newline="")
        handle.flush()
        return handle, csv.writer(handle)

    def eval_row(self, row: dict) -> None:
        self._write(self._eval, [row.get(c) for c in self.eval_columns])
        self.rows[0] += 1
        for key in self.eval_columns:
            if key not in ("step", "wall_s") and row.get(key) is not None:
                self.tb.add_scalar(f"eval/{key}", row[key], row["step"])

    def train_row(self, step: int, stats: dict[str, float]) -> None:
        self._write(self._train, [step, *[stats.get(c) for c in self.train_columns[1:]]])
        self.rows[1] += 1
        for key, value in stats.items():
            if value is not None:
                self.tb.add_scalar(f"train/{key}", value, step)

    def _write(self, target, values: list) -> None:
        if self.guard is not None:
            self.guard()
        handle, writer = target
        writer.writerow(["" if v is None else (f"{v:.6g}" if isinstance(v, float) else v) for v in values])
        handle.flush()

    def close(self) -> None:
        for handle, _ in (self._eval, self._train):
            handle.close()
        self.tb.close()
