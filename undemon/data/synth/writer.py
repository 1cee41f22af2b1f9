"""Write synthetic drives in the KITTI raw and KITTI odometry layouts, plus split lists.

Under ``OUT_DIR`` (sequence k of K, frame i; DATE = 2000_01_01, DRIVE = DATE_drive_%04d_sync % k):

KITTI raw (``layout`` "raw" or "both")::

    DATE/calib_cam_to_cam.txt           P_rect_02 / P_rect_03, S_rect_0x = (W, H), R_rect_00 = I
    DATE/calib_velo_to_cam.txt          R, T: velodyne -> camera 0 (= left camera here)
    DATE/DRIVE/image_02/data/%010d.png  left RGB      (image_03: right RGB)
    DATE/DRIVE/image_0x/timestamps.txt  one "2000-01-01 12:00:00.000000000"-style line a frame
    DATE/DRIVE/velodyne_points/data/%010d.bin   float32 x y z reflectance, velodyne frame
    DATE/DRIVE/proj_depth/groundtruth/image_02/%010d.png   dense left depth, uint16 = m * 256, 0 = none
    DATE/DRIVE/poses.txt                left-camera poses in frame 0's (KITTI 12-number lines; extra)

KITTI odometry (``layout`` "odometry" or "both"), sequence NN = %02d % k::

    sequences/NN/image_2/%06d.png, image_3/%06d.png, depth_2/%06d.png, velodyne/%06d.bin
    sequences/NN/calib.txt (P0 = P2, P1 = P3, Tr), sequences/NN/times.txt (i * 0.1 s)
    poses/NN.txt                        left-camera poses in frame 0's

Splits (monodepth2 format) in ``splits/``: ``{train,val,test}_files.txt`` for raw
(``DATE/DRIVE i l``) and ``odom_{train,val,test}_files.txt`` for odometry (``NN i l``). With K >= 3
the last sequence is test, the one before val, the rest train; K = 2: 0 train, 1 val and test;
K = 1: 0 in all three. Train and val list frames 1..N-2 (each has both neighbours; all frames
if N < 3), test lists every frame. ``synth.json`` records the parameters (preset and textures too).
Depth ground truth farther than 255 m (and the sky) is stored as 0.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import shutil
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from undemon.atomic import atomic_write_bytes, atomic_write_text
from undemon.data.synth.plain_writer import into_plain_layout
from undemon.data.synth.presets import DEFAULT_PRESET, get_preset
from undemon.data.synth.raw_names import DATE, drive_folder
from undemon.data.synth.resume import (
    PLAIN_STAGING,
    ResumeState,
    finished_drives,
    remove_record,
    render_settings,
    write_record,
)
from undemon.data.synth.rig import cam_to_cam_calib, projection_matrices
from undemon.data.synth.sequence import SynthSequence, make_sequence
from undemon.errors import BadInputError, OutputError
from undemon.formats.calib import write_cam_to_cam, write_odometry_calib, write_velo_to_cam
from undemon.formats.depth_png import encode_png16
from undemon.formats.poses import write_kitti_poses
from undemon.formats.splits import SplitEntry, write_split

__all__ = ["generate", "SynthSummary", "DATE", "drive_folder", "split_sequences", "LAYOUTS"]

LAYOUTS = ("raw", "odometry", "both")
MAX_STORED_DEPTH_M = 255.0
_CALIB_TIME = "01-Jan-2000 12:00:00"


@dataclass(frozen=True)
class SynthSummary:
    """What ``generate`` wrote: counts, paths and timing (``frames_per_second`` = stereo frames / s)."""

    out_dir: Path
    layout: str
    sequences: int
    frames: int
    height: int
    width: int
    seed: int
    seconds: float
    frames_per_second: float
    files: int
    drives: list[str] = field(default_factory=list)
    splits: dict[str, Path] = field(default_factory=dict)
    kept: int = 0  # finished drives kept by ``resume`` (not rendered again)
    resumed_complete: bool = False  # ``resume`` found a complete render (nothing interrupted), not an interrupted one


def split_sequences(sequences: int) -> dict[str, list[int]]:
    """Sequence indices of each split (see the module docstring)."""
    all_ = list(range(sequences))
    if sequences == 1:
        return {"train": all_, "val": all_, "test": all_}
    if sequences == 2:
        return {"train": [0], "val": [1], "test": [1]}
    return {"train": all_[:-2], "val": [sequences - 2], "test": [sequences - 1]}


def _check_args(layout: str, sequences: int, frames: int, height: int, width: int, seed: int) -> None:
    if layout not in LAYOUTS:
        raise BadInputError(f"layout must be one of {', '.join(LAYOUTS)}, got {layout!r}")
    for name, value, low in (("sequences", sequences, 1), ("frames", frames, 1), ("height", height, 8),
                             ("width", width, 8), ("seed", seed, 0)):
        if int(value) != value or value < low:
            raise BadInputError(f"{name} must be an integer >= {low}, got {value!r}")


def prepare_out_dir(out_dir: str | os.PathLike[str]) -> Path:
    """Create ``out_dir`` if needed; BadInputError if it is a file, OutputError if not writable."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise BadInputError(f"{out}: output folder is an existing file")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{out}: cannot create output folder ({exc.strerror or exc})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise OutputError(f"{out}: output folder is not writable")
    return out


def _png(rgb: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", np.ascontiguousarray(rgb[..., ::-1]))
    if not ok:
        raise OutputError("PNG encoding failed")
    return buf.tobytes()


def _timestamps(frames: int) -> str:
    lines = []
    for i in range(frames):
        ns = i * 100_000_000
        lines.append(f"2000-01-01 12:{ns // 60_000_000_000:02d}:{(ns // 1_000_000_000) % 60:02d}."
                     f"{ns % 1_000_000_000:09d}\n")
    return "".join(lines)


class _Writer:
    def __init__(self, out: Path, layout: str) -> None:
        self.out, self.layout, self.files = out, layout, 0
        self.raw = layout in ("raw", "both")
        self.odometry = layout in ("odometry", "both")

    def bytes(self, rel: str, data: bytes) -> None:
        atomic_write_bytes(self.out / rel, data)
        self.files += 1

    def text(self, rel: str, text: str) -> None:
        atomic_write_text(self.out / rel, text)
        self.files += 1

    def calibration(self, seq: SynthSequence) -> None:
        P2, P3 = projection_matrices(seq.camera, seq.baseline_m)
        if self.raw and seq.index == 0:
            write_cam_to_cam(self.out / DATE / "calib_cam_to_cam.txt", cam_to_cam_calib(seq.camera, seq.baseline_m),
                             _CALIB_TIME)
            write_velo_to_cam(self.out / DATE / "calib_velo_to_cam.txt", seq.velo_to_cam, _CALIB_TIME)
            self.files += 2
        if self.odometry:
            write_odometry_calib(self.out / "sequences" / f"{seq.index:02d}" / "calib.txt", P2, P3, P2, P3,
                                 seq.velo_to_cam)
            self.files += 1

    def frame(self, seq: SynthSequence, i: int) -> None:
        f = seq.render(i)
        left, right = _png(f.left), _png(f.right)
        depth = np.where(np.isfinite(f.depth) & (f.depth <= MAX_STORED_DEPTH_M), f.depth, 0.0)
        depth_png = encode_png16(depth)
        scan = np.ascontiguousarray(f.velodyne, dtype="<f4").tobytes()
        if self.raw:
            d = drive_folder(seq.index)
            self.bytes(f"{d}/image_02/data/{i:010d}.png", left)
            self.bytes(f"{d}/image_03/data/{i:010d}.png", right)
            self.bytes(f"{d}/proj_depth/groundtruth/image_02/{i:010d}.png", depth_png)
            self.bytes(f"{d}/velodyne_points/data/{i:010d}.bin", scan)
        if self.odometry:
            s = f"sequences/{seq.index:02d}"
            self.bytes(f"{s}/image_2/{i:06d}.png", left)
            self.bytes(f"{s}/image_3/{i:06d}.png", right)
            self.bytes(f"{s}/depth_2/{i:06d}.png", depth_png)
            self.bytes(f"{s}/velodyne/{i:06d}.bin", scan)

    def trajectory(self, seq: SynthSequence) -> None:
        poses = seq.trajectory.poses
        if self.raw:
            d = drive_folder(seq.index)
            stamps = _timestamps(seq.frames)
            for sub in ("image_02", "image_03", "velodyne_points"):
                self.text(f"{d}/{sub}/timestamps.txt", stamps)
            write_kitti_poses(self.out / d / "poses.txt", poses)
            self.files += 1
        if self.odometry:
            self.text(f"sequences/{seq.index:02d}/times.txt",
                      "".join(f"{t:.6e}\n" for t in seq.trajectory.times))
            write_kitti_poses(self.out / "poses" / f"{seq.index:02d}.txt", poses)
            self.files += 1

    def splits(self, sequences: int, frames: int) -> dict[str, Path]:
        written: dict[str, Path] = {}
        inner = list(range(1, frames - 1)) if frames >= 3 else list(range(frames))
        for name, members in split_sequences(sequences).items():
            ids = list(range(frames)) if name == "test" else inner
            if self.raw:
                path = self.out / "splits" / f"{name}_files.txt"
                write_split(path, [SplitEntry(drive_folder(k), i, "l") for k in members for i in ids])
                written[name] = path
            if self.odometry:
                path = self.out / "splits" / f"odom_{name}_files.txt"
                write_split(path, [SplitEntry(f"{k:02d}", i, "l") for k in members for i in ids])
                written[f"odom_{name}"] = path
        self.files += len(written)
        return written


_WORKER_CACHE: dict[tuple, SynthSequence] = {}


def _frame_job(out: Path, layout: str, seed: int, index: int, frames: int, height: int, width: int, i: int,
               preset: str = DEFAULT_PRESET, photos: bool = True) -> int:
    """Render and write frame ``i`` of sequence ``index`` in a worker process; returns the files written."""
    key = (seed, index, frames, height, width, preset, photos)
    if key not in _WORKER_CACHE:
        _WORKER_CACHE.clear()
        _WORKER_CACHE[key] = make_sequence(seed, index, frames, height, width, preset=preset, photos=photos)
    writer = _Writer(out, layout)
    writer.frame(_WORKER_CACHE[key], i)
    return writer.files


def _frame_pool(workers: int) -> ProcessPoolExecutor | None:
    """The worker processes for ``workers`` > 1 (fork where the platform has it), else None."""
    if workers <= 1:
        return None
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    return ProcessPoolExecutor(max_workers=int(workers), mp_context=ctx)


def _render_drives(writer: _Writer, pool: ProcessPoolExecutor | None, sequences: int, frames: int, height: int,
                   width: int, seed: int, preset: str, photos: bool, kept: frozenset[int],
                   progress: Callable[[int, int], None] | None) -> SynthSequence | None:
    """Render and write every drive not in ``kept`` (frames in ``pool`` when there is one); the last
    drive rendered (None when every drive was kept)."""
    total = sequences * frames
    done = 0
    seq = None
    for k in range(sequences):
        if k in kept:
            done += frames
            if progress is not None:
                progress(done, total)
            continue
        seq = make_sequence(seed, k, frames, height, width, preset=preset, photos=photos)
        writer.calibration(seq)
        if pool is None:
            for i in range(frames):
                writer.frame(seq, i)
                done += 1
                if progress is not None:
                    progress(done, total)
        else:
            jobs = [pool.submit(_frame_job, writer.out, writer.layout, seed, k, frames, height, width, i, preset,
                                photos)
                    for i in range(frames)]
            for job in as_completed(jobs):
                writer.files += job.result()
                done += 1
                if progress is not None:
                    progress(done, total)
        writer.trajectory(seq)
    return seq


def _synth_info(settings: dict[str, object], photo_textures: tuple[str, ...], seed: int, layout: str, sequences: int,
                frames: int, height: int, width: int, seq: SynthSequence) -> dict[str, object]:
    """The parameters that ``synth.json`` records (``photo_textures``: those used, empty for procedural only)."""
    cam = seq.camera
    info = {key: settings[key] for key in ("generator", "format_version", "preset", "textures")}
    info["photo_textures"] = list(photo_textures)
    info.update({"seed": seed, "layout": layout, "sequences": sequences, "frames": frames, "height": height,
                 "width": width})
    info.update({"frame_rate_hz": 10.0, "date": DATE, "baseline_m": seq.baseline_m,
                 "camera": {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy, "width": width,
                            "height": height},
                 "splits": {name: [drive_folder(k) for k in ks]
                            for name, ks in split_sequences(sequences).items()}})
    return info


def _generate_plain(out_dir: str | os.PathLike[str], sequences: int, resume: bool, **kwargs: Any) -> SynthSummary:
    """``generate`` in the plain layout: the drives rendered in the odometry layout into a staging
    folder inside ``out_dir`` (kept by an interrupted render, for ``resume``), then moved into the
    plain layout (``undemon.data.synth.plain_writer``)."""
    out = prepare_out_dir(out_dir)
    staging = out / PLAIN_STAGING
    if staging.exists() and not resume:
        shutil.rmtree(staging)
    summary = generate(staging, layout="odometry", sequences=sequences, resume=resume, **kwargs)
    files = into_plain_layout(staging, out, sequences)
    return replace(summary, out_dir=out, layout="plain", files=files)


def generate(out_dir: str | os.PathLike[str], layout: str = "both", sequences: int = 4, frames: int = 100,
             height: int = 256, width: int = 512, seed: int = 0,
             progress: Callable[[int, int], None] | None = None, workers: int = 1,
             preset: str = DEFAULT_PRESET, photos: bool = True, resume: bool = False) -> SynthSummary:
    """Render ``sequences`` drives of ``frames`` stereo frames at ``width`` x ``height`` into ``out_dir``.

    ``preset``: the distribution of drives (a name of ``undemon.data.synth.presets.PRESETS``);
    ``photos=False``: procedural textures only (no scikit-image needed).
    ``progress(done, total)`` is called after each frame; ``workers`` > 1 renders frames in that
    many processes (same bytes as one). Deterministic in ``seed``. ``resume``: keep the drives that
    an interrupted render with the same settings finished in ``out_dir`` and render the rest
    (``undemon.data.synth.resume``; the same bytes as one uninterrupted render). Raises
    BadInputError for bad arguments, an output path that is a file, or ``resume`` into a folder
    rendered with other settings; OutputError when the folder cannot be written.
    ``layout="plain"`` writes a plain stereo folder instead (``undemon.data.synth.plain_writer``).
    """
    if layout == "plain":
        return _generate_plain(out_dir, sequences, resume, frames=frames, height=height, width=width, seed=seed,
                               progress=progress, workers=workers, preset=preset, photos=photos)
    _check_args(layout, sequences, frames, height, width, seed)
    cfg = get_preset(preset)
    if photos:
        from undemon.data.synth.photo import load
        for name in cfg.photo_textures:  # fail early, with one line, if scikit-image is missing
            load(name)
    if int(workers) != workers or workers < 1:
        raise BadInputError(f"workers must be an integer >= 1, got {workers!r}")
    out = prepare_out_dir(out_dir)
    settings = render_settings(cfg.name, photos, seed, layout, frames, height, width)
    state = finished_drives(out, settings, sequences, drive_folder) if resume else ResumeState()
    kept = state.kept
    writer = _Writer(out, layout)
    start = time.perf_counter()
    pool = _frame_pool(workers)
    try:
        write_record(out, settings, sequences)
        seq = _render_drives(writer, pool, sequences, frames, height, width, seed, cfg.name, photos, kept, progress)
        splits = writer.splits(sequences, frames)
        if seq is None:  # every drive was kept: the rig is the same for all of them
            seq = make_sequence(seed, sequences - 1, frames, height, width, preset=cfg.name, photos=photos)
        info = _synth_info(settings, cfg.photo_textures if photos else (), seed, layout, sequences, frames, height,
                           width, seq)
        writer.text("synth.json", json.dumps(info, indent=2) + "\n")
        remove_record(out)
    except OSError as exc:
        raise OutputError(f"{out}: cannot write ({exc.strerror or exc}: {exc.filename or ''})") from None
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)
    seconds = time.perf_counter() - start
    rendered = (sequences - len(kept)) * frames
    return SynthSummary(out_dir=out, layout=layout, sequences=sequences, frames=frames, height=height, width=width,
                        seed=seed, seconds=seconds, frames_per_second=rendered / max(seconds, 1e-9),
                        files=writer.files, drives=[drive_folder(k) for k in range(sequences)], splits=splits,
                        kept=len(kept), resumed_complete=state.complete)
