"""Finishing an interrupted render (``undemon-synth --resume``): the settings record and finished drives.

``generate`` writes ``OUT/.undemon-synth.json`` (the settings that decide the pixels: generator
format, preset, textures, seed, layout, frames, height, width) before the first drive, and
``synth.json`` in its place when the render ends. A drive is finished once its trajectory is
written: ``poses.txt`` (raw) and ``poses/NN.txt`` (odometry) come after every frame, and every
file is written atomically, so a drive with them holds every frame whole. Resuming keeps those
drives and renders the others; the folder then holds the bytes an uninterrupted render writes.

Resuming a complete render (``synth.json``, nothing interrupted) keeps its drives and, with a
larger ``--sequences``, extends it; one with fewer drives than the folder holds is refused (resuming
renders drives, it removes none).

Example::

    settings = render_settings("train", True, 0, "raw", 100, 128, 256)
    state = finished_drives(out, settings, 30, drive_folder)   # BadInputError on other settings
    write_record(out, settings, 30)
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from undemon.atomic import atomic_write_text
from undemon.data.synth.raw_names import drive_folder
from undemon.errors import BadInputError
from undemon.wording import counted

__all__ = ["RECORD", "PLAIN_STAGING", "ResumeState", "render_settings", "finished_drives", "check_resumable",
           "write_record", "remove_record"]

RECORD = ".undemon-synth.json"
PLAIN_STAGING = ".undemon-synth-odometry"  # where the plain layout renders before moving drives into place
FORMAT_VERSION = 2


def render_settings(preset: str, photos: bool, seed: int, layout: str, frames: int, height: int,
                    width: int) -> dict[str, object]:
    """The options that decide a render's bytes, as ``synth.json`` names them (the drive count aside)."""
    return {"generator": "undemon-synth", "format_version": FORMAT_VERSION, "preset": preset,
            "textures": "photo+procedural" if photos else "procedural", "seed": seed, "layout": layout,
            "frames": frames, "height": height, "width": width}


@dataclass(frozen=True)
class ResumeState:
    """What ``--resume`` found: the finished drives it keeps, and whether the render was complete
    (``synth.json``: nothing was interrupted) or interrupted (the in-progress record)."""

    kept: frozenset[int] = frozenset()
    complete: bool = False


def _recorded(out: Path) -> tuple[dict[str, object], bool] | None:
    """(the record, whether it is a complete render's ``synth.json``), or None without one."""
    for name in (RECORD, "synth.json"):
        path = out / name
        if path.is_file():
            try:
                return json.loads(path.read_text()), name != RECORD
            except (OSError, ValueError):
                raise BadInputError(f"{path}: unreadable render record; render into a new folder, "
                                    f"or without --resume to render everything again") from None
    return None


def _check_drive_count(out: Path, recorded: dict[str, object], complete: bool, sequences: int) -> None:
    """Refuse a resume with fewer drives than the render there holds (complete) or was asked for
    (interrupted; records written before the count was kept say nothing): it would leave them."""
    before = recorded.get("sequences")
    if isinstance(before, int) and sequences < before:
        what = f"the complete render there holds {counted(before, 'drive')}" if complete else \
            f"the interrupted render there was of {counted(before, 'drive')}"
        raise BadInputError(f"{out}: cannot resume with --sequences {sequences}: {what}, and resuming removes "
                            f"none; give --sequences {before} or more, or render into another folder")


def _drive_finished(out: Path, k: int, layout: str, frames: int, drive_folder: Callable[[int], str]) -> bool:
    drive = out / drive_folder(k)
    checks = []
    if layout in ("raw", "both"):
        checks.append((drive / "poses.txt").is_file())
        checks.append(len(list((drive / "image_02" / "data").glob("*.png"))) == frames
                      if (drive / "image_02" / "data").is_dir() else False)
        if k == 0:
            checks.append((drive.parent / "calib_cam_to_cam.txt").is_file()
                          and (drive.parent / "calib_velo_to_cam.txt").is_file())
    if layout in ("odometry", "both"):
        seq = out / "sequences" / f"{k:02d}"
        checks.append((out / "poses" / f"{k:02d}.txt").is_file() and (seq / "calib.txt").is_file())
        checks.append(len(list((seq / "image_2").glob("*.png"))) == frames if (seq / "image_2").is_dir() else False)
    return all(checks)


def finished_drives(out: Path, settings: dict[str, object], sequences: int,
                    drive_folder: Callable[[int], str]) -> ResumeState:
    """The drives (< ``sequences``) in ``out`` that a render with ``settings`` finished.

    ``drive_folder(k)``: drive k's raw folder relative to ``out`` (``raw_names.drive_folder``).
    Raises BadInputError when ``out`` was rendered with other settings, holds drives but no record,
    or holds (or was asked for) more than ``sequences`` drives. An empty or new folder has none finished.
    """
    found = _recorded(out)
    if found is None:
        if (out / drive_folder(0)).parent.is_dir() or (out / "sequences").is_dir():
            raise BadInputError(f"{out}: holds drives but no record of the settings they were rendered with "
                                f"(synth.json); render into a new folder, or without --resume to render "
                                f"everything again")
        return ResumeState()
    recorded, complete = found
    differ = [key for key, value in settings.items() if recorded.get(key) != value]
    if differ:
        was = ", ".join(f"{key} {recorded.get(key)}" for key in differ)
        asked = ", ".join(f"{key} {settings[key]}" for key in differ)
        raise BadInputError(f"{out}: cannot resume: rendered with {was} (asked: {asked}); give the same options, "
                            f"or render into another folder")
    _check_drive_count(out, recorded, complete, sequences)
    layout, frames = str(settings["layout"]), int(settings["frames"])  # type: ignore[call-overload]
    kept = frozenset(k for k in range(sequences) if _drive_finished(out, k, layout, frames, drive_folder))
    return ResumeState(kept, complete)


def check_resumable(out_dir: str | Path, layout: str, preset: str, photos: bool, seed: int, frames: int,
                    height: int, width: int, sequences: int) -> None:
    """Raise BadInputError now (before any rendering) if ``out_dir`` cannot be resumed with these options."""
    out = Path(out_dir)
    if layout == "plain":
        out, layout = out / PLAIN_STAGING, "odometry"
    if out.is_dir():
        finished_drives(out, render_settings(preset, photos, seed, layout, frames, height, width), sequences,
                        drive_folder)


def write_record(out: Path, settings: dict[str, object], sequences: int) -> None:
    """Write the settings record of a render of ``sequences`` drives in progress (atomically)."""
    atomic_write_text(out / RECORD, json.dumps(settings | {"sequences": sequences}, indent=2) + "\n")


def remove_record(out: Path) -> None:
    """Remove the in-progress record once ``synth.json`` is written."""
    (out / RECORD).unlink(missing_ok=True)
