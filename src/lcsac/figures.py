"""Writing figures: matplotlib on the Agg backend (files only, no display) and one way to save and close.

Every figure lcsac draws (`lcsac plot`, `summarize`, `--targets`, `probe`, `rollout`) goes through here."""

from __future__ import annotations

from pathlib import Path


def pyplot():
    """matplotlib.pyplot on the Agg backend, imported on first use (a run that draws nothing never loads it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path: Path, formats: tuple[str, ...] = (".png", ".svg"), **kwargs) -> Path:
    """Write `fig` as `path` with each suffix in `formats` (png at 150 dpi unless `dpi` is given), then close
    it so that a loop of calls in one process does not hold every figure; returns the first file's path."""
    from lcsac.atomic import replacing

    for suffix in formats:
        options = {"dpi": 150, **kwargs} if suffix == ".png" else kwargs
        with replacing(path.with_suffix(suffix)) as tmp:  # a reader never sees half a figure
            fig.savefig(tmp, format=suffix[1:], **options)
    pyplot().close(fig)
    return path.with_suffix(formats[0])
