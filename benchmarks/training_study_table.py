"""The recipe study's table and curves, built from every side-by-side run in benchmarks/training/.

Usage: python benchmarks/training_study_table.py [STUDY_DIR ...]   (default: every study-*/ folder)

For each run of ``benchmarks/training_study.sh`` (one folder, arms side by side at equal wall
clock) it prints, per arm, the steps reached, the minutes of training (``undemon.train.run_log``:
start-up and compilation left out), the validation Abs Rel at a few common steps, the last
validation (Abs Rel, RMSE, d1) and the best, and, where ``ARM.eval/`` holds an arm's held-out evaluation (``undemon-eval`` JSON
files: depth_heldout.json, pose_heldout_NN.json, real_kitti_000008.json), those metrics; it draws each run's validation curves (Abs Rel
against step) to ``FOLDER/curves.png`` and writes the whole table to
``benchmarks/training/study_summary.md``. Compare arms only within one run.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cv2
import numpy as np

from undemon.train.run_log import read_run_log

HERE = Path(__file__).resolve().parent / "training"
COLOURS = [(40, 80, 230), (60, 160, 60), (200, 120, 30), (160, 60, 160), (30, 160, 200), (90, 90, 90)]


def arm_batch(readme: str, label: str) -> int | None:
    """The arm's --batch-size from its command in README.txt (the last one given wins; None: not given),
    for the logs that do not record their images per step."""
    for line in readme.splitlines():
        if line.startswith(f"arm {label}:"):
            words = line.split()
            sizes = [words[i + 1] for i, w in enumerate(words[:-1]) if w == "--batch-size"]
            if sizes:
                return int(sizes[-1])
    return None


def heldout_cells(folder: Path) -> str | None:
    """'heldout Abs Rel / d1 | step r / t_err % / length x | real Abs Rel' from an arm's eval folder."""
    if not (folder / "depth_heldout.json").is_file():
        return None
    depth = json.loads((folder / "depth_heldout.json").read_text())
    poses = [json.loads(p.read_text()) for p in sorted(folder.glob("pose_heldout_[0-9]*.json"))]
    mean = lambda key: float(np.mean([p[key] for p in poses])) if poses else float("nan")  # noqa: E731
    real = folder / "real_kitti_000008.json"
    real_abs = json.loads(real.read_text())["metrics"]["abs_rel"] if real.is_file() else float("nan")
    return (f"{depth['abs_rel']:.3f} / {depth['d1']:.3f} | {mean('step_corr'):.2f} / {mean('t_err_pct'):.1f} / "
            f"{mean('length_ratio'):.2f} | {real_abs:.3f}")


def draw(curves: dict[str, list[tuple[int, dict]]], path: Path, size: tuple[int, int] = (720, 420)) -> None:
    w, h = size
    img = np.full((h, w, 3), 255, np.uint8)
    points = [(s, m["abs_rel"]) for c in curves.values() for s, m in c]
    if not points:
        return
    smax = max(s for s, _ in points) or 1
    lo, hi = min(v for _, v in points), max(v for _, v in points)
    hi = hi if hi > lo else lo + 1e-3
    x0, y0, x1, y1 = 60, 20, w - 20, h - 40

    def xy(step: float, value: float) -> tuple[int, int]:
        return (int(x0 + (x1 - x0) * step / smax), int(y1 - (y1 - y0) * (value - lo) / (hi - lo)))

    cv2.rectangle(img, (x0, y0), (x1, y1), (0, 0, 0), 1)
    for frac in (0.0, 0.5, 1.0):
        v = lo + frac * (hi - lo)
        cv2.putText(img, f"{v:.3f}", (5, xy(0, v)[1] + 4), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 1)
    cv2.putText(img, f"step 0..{smax}  (validation Abs Rel)", (x0, h - 12), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                (0, 0, 0), 1)
    for i, (label, curve) in enumerate(curves.items()):
        col = COLOURS[i % len(COLOURS)]
        pts = np.array([xy(s, m["abs_rel"]) for s, m in curve], np.int32)
        if len(pts) > 1:
            cv2.polylines(img, [pts], False, col, 2)
        cv2.putText(img, label, (x1 - 150, y0 + 18 + 16 * i), cv2.FONT_HERSHEY_SIMPLEX, 0.45, col, 1)
    cv2.imwrite(str(path), img)


def at_step(curve: list[tuple[int, dict]], step: int) -> str:
    for s, m in curve:
        if s == step:
            return f"{m['abs_rel']:.3f}"
    return "-"


def main() -> None:
    folders = [Path(a) for a in sys.argv[1:]] or sorted(HERE.glob("study-*"))
    out = ["# Recipe study: every side-by-side run", "",
           "Built by `python benchmarks/training_study_table.py` from the raw logs in each folder "
           "(`README.txt` there: the machine, the commit, every arm's command). Validation Abs Rel on the "
           "data's validation drive (metric, no median scaling; 64 frames unless the run's config says "
           "otherwise) at common steps, and each "
           "arm's training speed (images/s over its logged intervals; the arms of a run shared the CPU "
           "side by side, so compare speeds and curves within a run only).", ""]
    for folder in folders:
        logs = sorted(folder.glob("*.log.jsonl"))
        if not logs:
            continue
        readme = (folder / "README.txt").read_text() if (folder / "README.txt").is_file() else ""
        curves, lasts, speeds, minutes, evals = {}, {}, {}, {}, {}
        for log in logs:
            label = log.name[: -len(".log.jsonl")]
            run = read_run_log(log, arm_batch(readme, label))
            curves[label] = [(v.step, v.metrics) for v in run.validations]
            lasts[label], speeds[label], minutes[label] = run.last_step, run.images_per_s, run.minutes
            evals[label] = heldout_cells(folder / f"{label}.eval")
        with_eval = any(evals.values())
        common = sorted(set.intersection(*[{s for s, _ in c} for c in curves.values()]))
        shown = [s for s in common if s > 0]
        shown = shown[:: max(1, len(shown) // 5)][-5:] if shown else []
        head = [ln for ln in readme.splitlines() if ln.startswith(("date:", "cpu:", "steps per arm", "config:",
                                                                     "note:"))]
        out += [f"## {folder.name}", "", *[f"- {ln}" for ln in head], "",
                "| arm | steps | minutes | images/s | " + " | ".join(f"step {s}" for s in shown)
                + " | last: Abs Rel / RMSE / d1 | best Abs Rel |"
                + (" held-out Abs Rel / d1 | step r / t_err % / length x | real frame Abs Rel |" if with_eval else ""),
                "|---|---|---|---|" + "---|" * len(shown) + "---|---|" + ("---|---|---|" if with_eval else "")]
        for label, curve in curves.items():
            last = curve[-1][1] if curve else None
            best = min((m["abs_rel"] for _, m in curve), default=float("nan"))
            tail = f"{last['abs_rel']:.3f} / {last['rmse']:.2f} / {last['d1']:.3f}" if last else "-"
            out.append(f"| {label} | {lasts[label]} | {minutes[label]:.0f} | {speeds[label]:.2f} | "
                       + " | ".join(at_step(curve, s) for s in shown)
                       + f" | {tail} | {best:.3f} |"
                       + (f" {evals[label] or '- | - | -'} |" if with_eval else ""))
        out += ["", f"![{folder.name}]({folder.name}/curves.png)", ""]
        draw(curves, folder / "curves.png")
    text = "\n".join(out) + "\n"
    (HERE / "study_summary.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
