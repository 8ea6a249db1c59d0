"""What a run writes as it goes: `eval.csv`, `train.csv` and TensorBoard event files under `tb/`."""

from __future__ import annotations

import csv
from pathlib import Path

EVAL_COLUMNS = ["step", "return_mean", "return_std", "success_mean", "wall_s"]


class RunLogger:
    """Appends rows to the run's CSV files (flushed at once, so a crash loses nothing written)."""

    def __init__(self, out: Path, train_columns: list[str]) -> None:
        from tensorboardX import SummaryWriter  # imported here: only runs with an output directory log

        self.train_columns = ["step", *train_columns]
        self._eval = self._open(out / "eval.csv", EVAL_COLUMNS)
        self._train = self._open(out / "train.csv", self.train_columns)
        self.tb = SummaryWriter(logdir=str(out / "tb"))

    @staticmethod
    def _open(path: Path, columns: list[str]):
        handle = path.open("w", newline="")
        writer = csv.writer(handle)
        writer.writerow(columns)
        handle.flush()
        return handle, writer

    def eval_row(self, row: dict) -> None:
        self._write(self._eval, [row.get(c) for c in EVAL_COLUMNS])
        for key in ("return_mean", "return_std", "success_mean"):
            if row.get(key) is not None:
                self.tb.add_scalar(f"eval/{key}", row[key], row["step"])

    def train_row(self, step: int, stats: dict[str, float]) -> None:
        self._write(self._train, [step, *[stats.get(c) for c in self.train_columns[1:]]])
        for key, value in stats.items():
            if value is not None:
                self.tb.add_scalar(f"train/{key}", value, step)

    @staticmethod
    def _write(target, values: list) -> None:
        handle, writer = target
        writer.writerow(["" if v is None else (f"{v:.6g}" if isinstance(v, float) else v) for v in values])
        handle.flush()

    def close(self) -> None:
        for handle, _ in (self._eval, self._train):
            handle.close()
        self.tb.close()
