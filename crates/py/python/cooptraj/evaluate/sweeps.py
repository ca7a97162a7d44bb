"""The paper's sweeps: minFDE@6 and minADE@6 against theta_gt for theta_type 0 and 1 (Fig. 3)
and against beta with the AOI's path (Fig. 4), as CSV files and PNG plots."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable, Dict, List, Optional, Sequence, Tuple

from ..atomic_io import save_figure_atomic, write_text_atomic
from .configs import EvalConfig, beta_sweep_configs, theta_sweep_configs
from .runs import ConfigResult

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "SWEEP_METRICS",
    "run_beta_sweep",
    "run_theta_sweep",
    "sweep_configs",
    "write_beta_sweep",
    "write_theta_sweep",
]

#: The metric columns of the sweep CSVs.
SWEEP_METRICS = ("minADE@6", "minFDE@6", "MR@6")

Evaluate = Callable[[EvalConfig], ConfigResult]


def sweep_configs() -> List[EvalConfig]:
    """Every setting of both sweeps (for sizing a progress bar)."""
    return theta_sweep_configs() + beta_sweep_configs()


def run_theta_sweep(evaluate: Evaluate) -> List[Dict[str, float]]:
    """Rows ``theta_type, theta_gt`` + :data:`SWEEP_METRICS`, theta_type major."""
    rows = []
    for c in theta_sweep_configs():
        m = evaluate(c).metrics()
        rows.append(
            {"theta_type": c.theta_type, "theta_gt": c.theta_gt, **{k: m[k] for k in SWEEP_METRICS}}
        )
    return rows


def run_beta_sweep(evaluate: Evaluate) -> List[Dict[str, float]]:
    """Rows ``beta`` + :data:`SWEEP_METRICS`, by increasing beta."""
    rows = []
    for c in beta_sweep_configs():
        m = evaluate(c).metrics()
        rows.append({"beta": c.beta, **{k: m[k] for k in SWEEP_METRICS}})
    return rows


def _csv(rows: Sequence[Dict[str, float]], keys: Sequence[str]) -> str:
    lines = [",".join([*keys, *SWEEP_METRICS])]
    for r in rows:
        lines.append(
            ",".join([*(f"{r[k]:.1f}" for k in keys), *(f"{r[k]:.6f}" for k in SWEEP_METRICS)])
        )
    return "\n".join(lines) + "\n"


def _figure() -> Tuple[Any, "Figure", Any]:
    """pyplot (on the Agg backend), a figure and its two axes side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    return plt, fig, axes


def _style(ax: "Axes", xlabel: str, metric: str) -> None:
    """Axis labels (the metric in metres), grid and legend of a sweep panel."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(f"{metric.replace('@', ' @ K=')} (m)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best")


def write_theta_sweep(out: Path, rows: Sequence[Dict[str, float]]) -> None:
    """``sweep_theta.csv`` and ``sweep_theta.png`` (theta_gt in percent on the x axis)."""
    write_text_atomic(out / "sweep_theta.csv", _csv(rows, ("theta_type", "theta_gt")))
    plt, fig, axes = _figure()
    for ax, metric in zip(axes, ("minFDE@6", "minADE@6")):
        for t in sorted({r["theta_type"] for r in rows}):
            sel = [r for r in rows if r["theta_type"] == t]
            ax.plot(
                [100 * r["theta_gt"] for r in sel],
                [r[metric] for r in sel],
                marker="o",
                markersize=3,
                label=f"θ_type = {100 * t:.0f} %",
            )
        _style(ax, "θ_gt (%)", metric)
    fig.suptitle("Cooperative actors other than the AOI (β = 1, θ_AOI = ×)")
    save_figure_atomic(fig, out / "sweep_theta.png")
    plt.close(fig)


def write_beta_sweep(
    out: Path, rows: Sequence[Dict[str, float]], reference: Optional[Dict[str, float]] = None
) -> None:
    """``sweep_beta.csv`` and ``sweep_beta.png``; ``reference`` (config I's metrics, the AOI
    not cooperative) is drawn as a dashed grey line."""
    write_text_atomic(out / "sweep_beta.csv", _csv(rows, ("beta",)))
    plt, fig, axes = _figure()
    betas = [r["beta"] for r in rows]
    for ax, metric in zip(axes, ("minFDE@6", "minADE@6")):
        if reference is not None and betas:
            ax.plot(
                [betas[0], betas[-1]],
                [reference[metric]] * 2,
                color="grey",
                linestyle="--",
                label="θ_AOI = ×",
            )
        ax.plot(betas, [r[metric] for r in rows], marker="o", markersize=3, label="θ_AOI = ✓")
        _style(ax, "scale factor β", metric)
    fig.suptitle("The AOI's path re-timed by β (θ_gt = 0)")
    save_figure_atomic(fig, out / "sweep_beta.png")
    plt.close(fig)
