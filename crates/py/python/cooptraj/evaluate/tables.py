"""The written tables of an evaluation: Table I as aligned text (the console), ``table.csv``
(MR as a fraction) and ``table.md``, and ``per_scene.csv`` (every counted scene's AOI errors
under each table configuration)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Dict, List, Sequence, Tuple

from .configs import METRIC_COLUMNS, EvalConfig

if TYPE_CHECKING:  # pragma: no cover
    from .runs import ConfigResult

__all__ = [
    "PER_SCENE_COLUMNS",
    "TableRow",
    "format_table",
    "per_scene_csv",
    "table_csv",
    "table_markdown",
]

TableRow = Tuple[EvalConfig, Dict[str, float]]


def _fmt_mr(v: float) -> str:
    return f"{100 * v:.1f} %"


def _params(c: EvalConfig) -> List[str]:
    if c.baseline:
        return ["N/A", "N/A", "N/A"]
    return [
        f"{100 * c.theta_gt:.0f} %",
        f"{100 * c.theta_type:.0f} %",
        "yes" if c.theta_aoi else "no",
    ]


def _display_rows(rows: Sequence[TableRow]) -> List[List[str]]:
    out = []
    for c, m in rows:
        cells = [c.name, *_params(c)]
        for col in METRIC_COLUMNS:
            cells.append(_fmt_mr(m[col]) if col.startswith("MR") else f"{m[col]:.3f}")
        out.append(cells)
    return out


_HEADER = ["config", "θ_gt", "θ_type", "θ_AOI", *METRIC_COLUMNS]


def format_table(rows: Sequence[TableRow]) -> str:
    """Table I as aligned text."""
    body = _display_rows(rows)
    widths = [max(len(r[i]) for r in [_HEADER, *body]) for i in range(len(_HEADER))]
    lines = []
    for r in [_HEADER, *body]:
        lines.append(
            "  ".join(
                cell.ljust(w) if i == 0 else cell.rjust(w)
                for i, (cell, w) in enumerate(zip(r, widths))
            )
        )
    lines.insert(1, "-" * len(lines[0]))
    return "\n".join(lines)


def table_csv(rows: Sequence[TableRow]) -> str:
    """``config`` + :data:`METRIC_COLUMNS` (MR as a fraction), six decimals."""
    lines = [",".join(["config", *METRIC_COLUMNS])]
    for c, m in rows:
        lines.append(",".join([c.name, *(f"{m[col]:.6f}" for col in METRIC_COLUMNS)]))
    return "\n".join(lines) + "\n"


def table_markdown(rows: Sequence[TableRow], scenes: int, counted: int) -> str:
    """Table I as Markdown, with the scene count."""
    head = "| " + " | ".join(_HEADER) + " |"
    rule = "|" + "|".join(["---"] + [":-:"] * 3 + ["--:"] * len(METRIC_COLUMNS)) + "|"
    body = ["| " + " | ".join(r) + " |" for r in _display_rows(rows)]
    note = (
        f"{counted} of {scenes} scenes evaluated (AOIs with all 30 future steps observed); "
        "@K: the K most probable modes; beta 1; MR: minFDE > 2 m."
    )
    return "\n".join([head, rule, *body, "", note]) + "\n"


#: The per-scene columns of ``per_scene.csv``, each as ``<config> <column>``.
PER_SCENE_COLUMNS = ("minFDE@6", "minADE@6", "minFDE@1", "minADE@1")


def per_scene_csv(results: Sequence[Tuple[EvalConfig, "ConfigResult"]]) -> str:
    """One row per counted scene (in evaluation order): ``scene``, then for each configuration
    ``<config> minFDE@6``, ``minADE@6``, ``minFDE@1``, ``minADE@1`` in metres, six decimals.
    Every configuration counts the same scenes (the AOI's observed future does not depend on the
    cooperative draws); a mismatch raises ``ValueError``."""
    names = results[0][1].scene_names
    for c, r in results:
        if r.scene_names != names:
            raise ValueError(
                f"configuration {c.name} counted other scenes than {results[0][0].name}"
            )
    head = ["scene"] + [f"{c.name} {col}" for c, _ in results for col in PER_SCENE_COLUMNS]
    cols = []
    for _, r in results:
        cols += [r.k6.fde, r.k6.ade, r.k1.fde, r.k1.ade]
    lines = [",".join(head)]
    for i, name in enumerate(names):
        lines.append(",".join([name, *(f"{float(v[i]):.6f}" for v in cols)]))
    return "\n".join(lines) + "\n"
