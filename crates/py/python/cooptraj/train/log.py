"""The trainer's log: a CSV row per step (validation metrics on the steps that validated),
appended and flushed as training goes, and a PNG of the loss and validation curves against
samples seen, rewritten atomically (temporary file + ``os.replace``)."""

from __future__ import annotations

import csv
import math
import os
from pathlib import Path
from typing import Dict, List, Optional, Sequence

import numpy as np

from .validation import GAPS, VAL_CONFIGS

__all__ = ["LOG_COLUMNS", "RunLog"]

#: The columns every row has; validation columns follow them.
#: Above this many steps the loss curve is drawn from bins (matplotlib is slow on long lines).
_MAX_POINTS = 2000
LOG_COLUMNS = ["step", "epoch", "samples_seen", "loss", "pos", "cls", "lr", "samples_per_s"]


def _num(value: object) -> float:
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan


class RunLog:
    """``log.csv`` and ``curves.png`` in ``out``. When resuming at ``resume_step``, the rows of
    the old log up to that step are kept (later ones, written after the checkpoint by a run that
    then stopped, are dropped), so the log reads as one run."""

    def __init__(
        self, out: Path, val_columns: Sequence[str], resume_step: Optional[int] = None
    ) -> None:
        self.csv_path, self.png_path = out / "log.csv", out / "curves.png"
        self.columns = LOG_COLUMNS + list(val_columns)
        # What the plot needs: every step's samples seen and loss, and the validated rows.
        self.seen: List[float] = []
        self.loss: List[float] = []
        self.val_rows: List[Dict[str, str]] = []
        kept: List[Dict[str, str]] = []
        if resume_step is not None and self.csv_path.is_file():
            with open(self.csv_path, newline="") as f:
                kept = [r for r in csv.DictReader(f) if int(r["step"]) <= resume_step]
        tmp = self.csv_path.with_name(f".{self.csv_path.name}.tmp-{os.getpid()}")
        with open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, self.columns, extrasaction="ignore")
            w.writeheader()
            w.writerows(kept)
        os.replace(tmp, self.csv_path)
        for row in kept:
            self._remember(row)
        self._file = open(self.csv_path, "a", newline="")
        self._writer = csv.DictWriter(self._file, self.columns, extrasaction="ignore")

    def _remember(self, row: Dict[str, str]) -> None:
        self.seen.append(_num(row["samples_seen"]))
        self.loss.append(_num(row["loss"]))
        if row.get("val_I_minFDE6"):
            self.val_rows.append(row)

    def write(self, values: Dict[str, object]) -> None:
        row = {k: ("" if values.get(k) is None else _fmt(values[k])) for k in self.columns}
        self._remember(row)
        self._writer.writerow(row)
        self._file.flush()

    def close(self) -> None:
        self._file.close()

    def plot(self) -> None:
        """Rewrites ``curves.png``: training loss, validation K=6 minFDE per configuration, and
        the gaps III - I and VI - IV, each against samples seen."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.ticker import EngFormatter

        seen, loss = np.asarray(self.seen), np.asarray(self.loss)
        fig, axes = plt.subplots(1, 3, figsize=(16, 4.5))
        ax = axes[0]
        if len(loss) <= _MAX_POINTS:
            ax.plot(seen, loss, lw=0.5, alpha=0.35, color="C0", label="loss")
            window = max(1, len(loss) // 50)
            if window > 1:  # trailing mean over `window` steps
                c = np.concatenate([[0.0], np.cumsum(loss)])
                n = np.minimum(np.arange(1, len(loss) + 1), window)
                smooth = (c[1:] - c[np.arange(1, len(loss) + 1) - n]) / n
                ax.plot(seen, smooth, color="C0", label=f"loss (trailing mean of {window} steps)")
        else:  # long runs: the mean and the range of equal bins of steps (a fast plot)
            bins = np.array_split(np.arange(len(loss)), _MAX_POINTS // 2)
            x = np.array([seen[i].mean() for i in bins])
            lo = np.array([loss[i].min() for i in bins])
            hi = np.array([loss[i].max() for i in bins])
            ax.fill_between(x, lo, hi, color="C0", alpha=0.2, lw=0, label="loss range")
            size = len(bins[0])
            label = f"loss (mean of {size}-step bins)"
            ax.plot(x, [loss[i].mean() for i in bins], color="C0", label=label)
        ax.set(xlabel="samples seen", ylabel="training loss (pos + cls)", title="training loss")
        ax.legend()
        val = self.val_rows
        vseen = [_num(r["samples_seen"]) for r in val]
        for i, name in enumerate(VAL_CONFIGS):
            axes[1].plot(
                vseen, [_num(r[f"val_{name}_minFDE6"]) for r in val], "o-", ms=3, label=name
            )
        axes[1].set(xlabel="samples seen", ylabel="minFDE (K=6), m", title="validation minFDE")
        for gap, a, b, k in GAPS:  # a log of before K=1 gaps has no such column: blank
            style = "o-" if k == 6 else "s--"
            ys = [_num(r.get(gap)) for r in val]
            axes[2].plot(vseen, ys, style, ms=3, label=f"{a} - {b}, K={k}")
        axes[2].axhline(0.0, color="grey", lw=0.5)
        axes[2].set(xlabel="samples seen", ylabel="minFDE gap, m", title="cooperative gain")
        for ax in axes[1:]:
            if val:
                ax.legend()
        for ax in axes:  # 400000 as 400k: full numbers run into each other on long runs
            ax.xaxis.set_major_formatter(EngFormatter(sep=""))
        fig.tight_layout()
        tmp = self.png_path.with_name(f".{self.png_path.name}.tmp-{os.getpid()}")
        fig.savefig(tmp, format="png", dpi=100)
        plt.close(fig)
        os.replace(tmp, self.png_path)


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
