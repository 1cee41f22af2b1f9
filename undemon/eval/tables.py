"""Plain-text result tables in the paper's column order (numpy-free formatting helpers)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["DEPTH_COLUMNS", "POSE_COLUMNS", "SFM_POSE_COLUMNS", "mean_over_sequences", "format_table",
           "format_depth_table", "format_pose_table"]

#: (key, header) of the depth table: errors (lower is better) | accuracies (higher is better).
DEPTH_COLUMNS: tuple[tuple[str, str], ...] = (
    ("abs_rel", "Abs Rel"), ("sq_rel", "Sq Rel"), ("rmse", "RMSE"), ("rmse_log", "RMSE log"),
    ("d1_all", "D1-all %"), ("d1", "d<1.25"), ("d2", "d<1.25^2"), ("d3", "d<1.25^3"))

#: (key, header) of the pose table, snippet ATE first (the paper's t_ate / r_ate).
POSE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("ate_snippet_m", "ATE snip m"), ("re_snippet_rad", "RE snip rad"), ("ate_se3_rmse_m", "ATE SE3 m"),
    ("ate_sim3_rmse_m", "ATE Sim3 m"), ("rpe_trans_rmse_m", "RPE t m"), ("rpe_rot_rmse_deg", "RPE r deg"),
    ("t_err_pct", "t_err %"), ("r_err_deg_per_100m", "r_err deg/100m"), ("step_corr", "step r"),
    ("length_ratio", "length x"))

#: (key, header) of the optional SfMLearner-form snippet columns (per-window predictions).
SFM_POSE_COLUMNS: tuple[tuple[str, str], ...] = (("ate_snippet_sfm_m", "ATE win m"), ("re_snippet_sfm_rad",
                                                                                      "RE win rad"))


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        if math.isnan(value):
            return "n/a"
        return f"{value:.4f}" if abs(value) < 1000 else f"{value:.1f}"
    return str(value)


def mean_over_sequences(per_seq: Mapping[str, Mapping[str, Any]], keys: Sequence[str]) -> dict[str, float]:
    """Mean of each numeric key over the sequences, ignoring NaN (NaN if no sequence has a number)."""
    out: dict[str, float] = {}
    for key in keys:
        vals = [float(m[key]) for m in per_seq.values()
                if isinstance(m.get(key), (int, float)) and not math.isnan(float(m[key]))]
        out[key] = sum(vals) / len(vals) if vals else float("nan")
    return out


def format_table(header: Sequence[str], rows: Sequence[Sequence[Any]], sep_after: int | None = None) -> str:
    """Right-aligned columns; ``sep_after``: draw '|' after that many columns (the first is the row name)."""
    cells = [list(header)] + [[_fmt(v) for v in row] for row in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]

    def line(row: list[str]) -> str:
        parts = [row[0].ljust(widths[0])] + [c.rjust(w) for c, w in zip(row[1:], widths[1:])]
        if sep_after is not None and 0 < sep_after < len(parts):
            parts.insert(sep_after, "|")
        return "  ".join(parts).rstrip()

    out = [line(cells[0]), "-" * len(line(cells[0]))]
    out += [line(r) for r in cells[1:]]
    return "\n".join(out)


def format_depth_table(rows: Mapping[str, Mapping[str, Any]], with_d1_all: bool | None = None) -> str:
    """Depth table: one row per name (e.g. "garg 80 m"), columns Abs Rel .. RMSE log [D1-all] | d1 d2 d3.

    ``with_d1_all`` defaults to whether any row has a ``d1_all`` value.
    """
    if with_d1_all is None:
        with_d1_all = any("d1_all" in m for m in rows.values())
    cols = [c for c in DEPTH_COLUMNS if with_d1_all or c[0] != "d1_all"]
    header = [""] + [h for _, h in cols]
    body = [[name] + [m.get(k) for k, _ in cols] for name, m in rows.items()]
    n_err = 5 if with_d1_all else 4
    return format_table(header, body, sep_after=1 + n_err)


def format_pose_table(per_seq: Mapping[str, Mapping[str, Any]], include_mean: bool = True) -> str:
    """Pose table: one row per sequence, and a "mean" row (NaN-aware) when there are several.

    The SfMLearner-form snippet columns (``SFM_POSE_COLUMNS``) follow the chained ones when any
    sequence has them.
    """
    sfm = [c for c in SFM_POSE_COLUMNS if any(c[0] in m for m in per_seq.values())]
    columns = [*POSE_COLUMNS[:2], *sfm, *POSE_COLUMNS[2:]]
    keys = [k for k, _ in columns]
    header = ["Seq"] + [h for _, h in columns]
    body = [[name] + [m.get(k) for k in keys] for name, m in per_seq.items()]
    if include_mean and len(per_seq) > 1:
        mean = mean_over_sequences(per_seq, keys)
        body.append(["mean"] + [mean[k] for k in keys])
    return format_table(header, body, sep_after=3 + len(sfm))
