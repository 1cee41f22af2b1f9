"""Ground truth and saved predictions for the depth benchmarks (numpy, torch-free).

Eigen split (KITTI raw, a split line = ``DATE/DATE_drive_NNNN_sync FRAME SIDE``):
ground truth from ``DRIVE/velodyne_points/data/%010d.bin`` projected with ``DATE/calib_cam_to_cam.txt``
and ``DATE/calib_velo_to_cam.txt`` (:func:`undemon.eval.velodyne_gt.velodyne_to_depth_map`),
or from the 16-bit PNGs ``DRIVE/proj_depth/groundtruth/image_0X/%010d.png`` (metres x 256).

KITTI split (KITTI stereo 2015, a split line = ``training/image_2/NNNNNN_10.png``): ground-truth
disparity ``training/disp_noc_0/NNNNNN_10.png`` / 256 in pixels, depth = f_x b / disparity with
f_x and b from ``training/calib_cam_to_cam/NNNNNN.txt`` (monodepth's focal table by image width
and b = 0.54 m when that file is missing).

3D object layout (KITTI object benchmark, a split line = ``training/image_2/NNNNNN.png``, or
``--split object``: every ``image_2/*.png`` of the data folder with a scan): ground truth from
``training/velodyne/NNNNNN.bin`` projected with that frame's ``training/calib/NNNNNN.txt``
(``P2 @ R0_rect @ Tr_velo_to_cam``, the same convention as the Eigen split), evaluated as the
Eigen split is (crop, cap, metric); f_x and b from the same file.

A plain stereo folder (``--split plain``: ``DIR/left/*.png`` or ``DIR/<drive>/left/*.png`` with
``depth/STEM.png`` beside ``left/``, metres x 256, as ``undemon-synth --layout plain`` writes):
that ground truth, f_x and b from the folder's ``calib.yaml``, scored as the Eigen split.

Saved predictions (``.npy`` / ``.npz``), one map per split line, in split order:
``.npy`` = [N, H, W] maps ([H, W] for one; [N, 1, H, W] and [N, 2, H, W] use channel 0 = left),
disparities as a fraction of the image width (the network's output) unless the reader is told
they are depths (``undemon.eval.predictions``); ``.npz`` holds either ``disp`` (the same)
or ``depth`` ([N, H, W] metres, NaN = no prediction), or a single array taken as ``disp``. A disparity map d is
resized (bilinear) to the ground truth's size W x H and converted with that frame's camera:
depth = f_x b / (d W), f_x in pixels at width W (docs/DESIGN.md section 8).
"""

from __future__ import annotations

import re
import zipfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from undemon.disparity import depth_from_disparity_px
from undemon.errors import BadInputError
from undemon.eval.velodyne_gt import velodyne_to_depth_map
from undemon.formats.image import image_size

__all__ = ["DepthSample", "KITTI_STEREO_FOCAL_BY_WIDTH", "read_depth_split", "split_image_stems",
           "raw_depth_samples", "stereo2015_samples", "object_split", "object_samples", "plain_split",
           "plain_samples", "load_predictions", "disparity_to_depth"]

#: monodepth's fallback focal lengths (pixels) of KITTI stereo 2015 images by image width.
KITTI_STEREO_FOCAL_BY_WIDTH: dict[int, float] = {1242: 721.5377, 1241: 718.856, 1224: 707.0493,
                                                 1226: 708.2875, 1238: 718.3351}
KITTI_BASELINE_M = 0.54


@dataclass
class DepthSample:
    """One evaluation image: ground truth at its native size and the camera to convert disparities.

    gt_depth: [H, W] float32 metres (0 = none); fx: pixels at width W; baseline: metres;
    gt_disp_px: [H, W] ground-truth disparity in pixels (KITTI split only, 0 = none);
    image: the input image of that frame (for running a model).
    """

    name: str
    gt_depth: np.ndarray
    fx: float
    baseline: float
    image: Path
    gt_disp_px: np.ndarray | None = None

    @property
    def height(self) -> int:
        return int(self.gt_depth.shape[0])

    @property
    def width(self) -> int:
        return int(self.gt_depth.shape[1])


def _require(path: Path, what: str) -> Path:
    if not path.is_file():
        raise BadInputError(f"{path}: {what} not found")
    return path


def _image_file(folder: Path, stem: str) -> Path:
    for ext in (".png", ".jpg"):
        p = folder / f"{stem}{ext}"
        if p.is_file():
            return p
    return folder / f"{stem}.png"


def _gt_png_path(root: Path, folder: str, cam: str, frame: int) -> Path:
    """proj_depth PNG inside the drive folder, or in the KITTI depth-benchmark trees train/ val/."""
    drive = folder.split("/")[-1]
    candidates = [root / folder / "proj_depth" / "groundtruth" / cam / f"{frame:010d}.png"]
    candidates += [root / sub / drive / "proj_depth" / "groundtruth" / cam / f"{frame:010d}.png"
                   for sub in ("train", "val")]
    for c in candidates:
        if c.is_file():
            return c
    return candidates[0]


def read_depth_split(split: str | Path) -> tuple[str, list]:
    """("raw", SplitEntry list), ("stereo2015" or "object", relative image paths) of a depth split.

    ``split``: "eigen" (the packaged Eigen test split), "kitti" (the packaged stereo 2015 split)
    or a split file; a file whose every line is ``.../image_2/NNNNNN_NN.png`` is a stereo 2015
    split, one of ``.../image_2/NNNNNN.png`` lines an object-layout split ("object"), any other is
    read as KITTI raw lines (``DATE/DRIVE FRAME SIDE``).
    """
    from undemon.formats import packaged_split, read_split

    if split == "eigen":
        path = Path(packaged_split("test_files_eigen.txt"))
    elif split == "kitti":
        path = Path(packaged_split("test_files_stereo.txt"))
    else:
        path = Path(split)
        if not path.is_file():
            raise BadInputError(f"{path}: split file not found (or use eigen / kitti)")
    lines = [ln.strip() for ln in path.read_text().splitlines() if ln.strip()]
    if not lines:
        raise BadInputError(f"{path}: split file is empty")
    if all(re.fullmatch(r"(.*/)?image_2/\d+_\d+\.png", ln) for ln in lines):  # training/image_2/000000_10.png
        return "stereo2015", lines
    if all(re.fullmatch(r"(.*/)?image_2/\d+\.(png|jpg)", ln) for ln in lines):  # training/image_2/000008.png
        return "object", lines
    return "raw", list(read_split(path))


def split_image_stems(kind: str, entries: Sequence) -> list[str]:
    """The image file name (without extension) of each split line, in order (as ``undemon-infer`` names outputs)."""
    if kind in ("stereo2015", "object", "plain"):
        return [Path(str(e).strip()).stem for e in entries]
    return [f"{e.frame:010d}" for e in entries]


def raw_depth_samples(root: Path, entries: Sequence, gt_source: str = "velodyne",
                      pixel_offset: int = 1) -> Iterator[DepthSample]:
    """Eigen-style samples of a KITTI raw ``root`` for split ``entries`` (``.folder``, ``.frame``, ``.side``).

    gt_source: "velodyne" (projected scans) or "png" (proj_depth/groundtruth PNGs).
    pixel_offset: of the velodyne projection, 1 = KITTI devkit / monodepth (published numbers),
    0 = plain 0-based pixels (see :mod:`undemon.eval.velodyne_gt`).
    """
    from undemon.formats import (
        read_cam_to_cam,
        read_depth_png,
        read_velo_to_cam,
        read_velodyne,
        stereo_from_projections,
    )

    if gt_source not in ("velodyne", "png"):
        raise BadInputError(f"unknown ground-truth source {gt_source!r}: use velodyne or png")
    root = Path(root)
    calibs: dict[str, tuple[dict, np.ndarray | None]] = {}
    for e in entries:
        folder, frame, side = str(e.folder), int(e.frame), str(getattr(e, "side", "l") or "l")
        if side not in ("l", "r"):
            raise BadInputError(f"split entry {folder} {frame}: side must be l or r, got {side!r}")
        cam_id = "02" if side == "l" else "03"
        date = folder.split("/")[0]
        if date not in calibs:
            c2c = read_cam_to_cam(_require(root / date / "calib_cam_to_cam.txt", "camera calibration"))
            v2c = None
            if gt_source == "velodyne":
                v2c = read_velo_to_cam(_require(root / date / "calib_velo_to_cam.txt", "velodyne calibration"))
            calibs[date] = (c2c, v2c)
        c2c, v2c = calibs[date]
        P = np.asarray(c2c[f"P_rect_{cam_id}"], dtype=np.float64)
        _, _, _, _, baseline = stereo_from_projections(c2c["P_rect_02"], c2c["P_rect_03"],
                                                       str(root / date / "calib_cam_to_cam.txt"))
        name = f"{folder} {frame:010d} {side}"
        if gt_source == "velodyne":
            velo = read_velodyne(_require(root / folder / "velodyne_points" / "data" / f"{frame:010d}.bin",
                                          "velodyne scan"))
            width, height = (int(round(v)) for v in np.asarray(c2c[f"S_rect_{cam_id}"]).ravel()[:2])
            gt = velodyne_to_depth_map(velo, P, c2c["R_rect_00"], v2c, height, width, pixel_offset)
        else:
            gt = read_depth_png(_require(_gt_png_path(root, folder, f"image_{cam_id}", frame),
                                         "ground-truth depth PNG"))
        image = _image_file(root / folder / f"image_{cam_id}" / "data", f"{frame:010d}")
        yield DepthSample(name, gt.astype(np.float32), float(P[0, 0]), float(abs(baseline)), image)


def stereo2015_samples(root: Path, entries: Sequence[str]) -> Iterator[DepthSample]:
    """KITTI stereo 2015 samples for lines like ``training/image_2/000000_10.png``."""
    from undemon.formats import read_cam_to_cam, read_disparity_png, stereo_from_projections

    root = Path(root)
    for line in entries:
        rel = Path(str(line).strip())
        stem = rel.stem  # 000000_10
        base = rel.parent.parent  # training
        disp = read_disparity_png(_require(root / base / "disp_noc_0" / f"{stem}.png", "ground-truth disparity"))
        h, w = disp.shape
        calib = root / base / "calib_cam_to_cam" / f"{stem.split('_')[0]}.txt"
        if calib.is_file():
            c2c = read_cam_to_cam(calib)
            fx, _, _, _, baseline = stereo_from_projections(c2c["P_rect_02"], c2c["P_rect_03"], str(calib))
            baseline = abs(baseline)
        elif w in KITTI_STEREO_FOCAL_BY_WIDTH:
            fx, baseline = KITTI_STEREO_FOCAL_BY_WIDTH[w], KITTI_BASELINE_M
        else:
            raise BadInputError(f"{calib}: calibration not found and no known focal length for width {w}")
        depth = np.nan_to_num(depth_from_disparity_px(disp, fx, baseline), nan=0.0)  # ground truth: 0 = none
        yield DepthSample(str(rel), depth, float(fx), float(baseline), root / rel, gt_disp_px=disp)


def object_split(root: Path) -> list[str]:
    """The split lines (relative to ``root``) of every frame of an object-layout folder with a scan:
    ``image_2/*.png|jpg`` of ``root`` (or of ``root/training``) whose ``velodyne/STEM.bin`` exists."""
    root = Path(root)
    base = next((b for b in (root, root / "training") if (b / "image_2").is_dir()), None)
    if base is None:
        raise BadInputError(f"{root}: no image_2/ folder (the KITTI object layout: image_2/, velodyne/, calib/)")
    images = sorted(p for p in (base / "image_2").iterdir() if p.suffix in (".png", ".jpg") and
                    re.fullmatch(r"\d+", p.stem) and (base / "velodyne" / f"{p.stem}.bin").is_file())
    if not images:
        raise BadInputError(f"{base / 'image_2'}: no NNNNNN.png frame with a scan in {base / 'velodyne'}")
    return [str(p.relative_to(root)) for p in images]


def object_samples(root: Path, entries: Sequence[str], pixel_offset: int = 1) -> Iterator[DepthSample]:
    """KITTI object-layout samples for lines like ``training/image_2/000008.png``: the frame's scan
    projected with its own ``calib/NNNNNN.txt`` at the image's size (``pixel_offset`` as in
    :func:`raw_depth_samples`)."""
    from undemon.formats import read_object_calib, read_velodyne, stereo_from_projections

    root = Path(root)
    for line in entries:
        rel = Path(str(line).strip())
        image = root / rel
        base = rel.parent.parent
        calib_path = _require(root / base / "calib" / f"{rel.stem}.txt", "object calibration")
        calib = read_object_calib(calib_path)
        fx, _, _, _, baseline = stereo_from_projections(calib["P2"], calib["P3"], str(calib_path))
        velo = read_velodyne(_require(root / base / "velodyne" / f"{rel.stem}.bin", "velodyne scan"))
        width, height = image_size(image)
        gt = velodyne_to_depth_map(velo, calib["P2"], calib["R0_rect"], calib["Tr_velo_to_cam"], height, width,
                                   pixel_offset)
        yield DepthSample(str(rel), gt.astype(np.float32), float(fx), float(abs(baseline)), image)


def plain_split(root: Path) -> list[str]:
    """The split lines (relative to ``root``) of every left frame of a plain stereo folder that has a
    ground-truth ``depth/STEM.png`` beside its ``left/``."""
    from undemon.formats.plain import plain_drives

    root = Path(root)
    lines = [str(f.relative_to(root)) for d in plain_drives(root) for f in d.left
             if (d.folder / "depth" / f"{f.stem}.png").is_file()]
    if not lines:
        raise BadInputError(f"{root}: no depth/STEM.png ground truth beside left/ (undemon-synth --layout plain "
                            "writes it; a rig's own folder has none: evaluate its poses, or give a split)")
    return lines


def plain_samples(root: Path, entries: Sequence[str]) -> Iterator[DepthSample]:
    """Samples of a plain stereo folder for lines like ``left/000003.png`` or ``00/left/000003.png``:
    ``depth/STEM.png`` ground truth, camera and baseline from the drive's ``calib.yaml``."""
    from undemon.formats import find_calibration, read_depth_png
    from undemon.formats.stereo_calib import read_stereo_calibration

    root = Path(root)
    for line in entries:
        rel = Path(str(line).strip())
        image = root / rel
        drive = image.parent.parent
        gt = read_depth_png(_require(drive / "depth" / f"{rel.stem}.png", "ground-truth depth PNG"))
        calib = find_calibration(image)
        if calib is None:
            raise BadInputError(f"{drive}: no calib.yaml for {rel}")
        rig = read_stereo_calibration(calib)
        camera = rig.camera(gt.shape[1], gt.shape[0])
        yield DepthSample(str(rel), gt.astype(np.float32), float(camera.fx), float(rig.baseline_m), image)


def load_predictions(path: Path) -> tuple[np.ndarray, str]:
    """([N, H, W] float32 maps, kind) from a ``.npy`` / ``.npz`` file; kind is "disp" or "depth"."""
    path = Path(path)
    if not path.is_file():
        raise BadInputError(f"{path}: prediction file not found")
    try:
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as data:
                keys = list(data.keys())
                if "depth" in keys:
                    arr, kind = data["depth"], "depth"
                elif "disp" in keys:
                    arr, kind = data["disp"], "disp"
                elif len(keys) == 1:
                    arr, kind = data[keys[0]], "disp"
                else:
                    raise BadInputError(f"{path}: expected an array named disp or depth, found {keys}")
        elif path.suffix == ".npy":
            arr, kind = np.load(path, mmap_mode="r", allow_pickle=False), "disp"  # read per image
        else:
            raise BadInputError(f"{path}: predictions must be a .npy or .npz file")
    except BadInputError:
        raise
    except (ValueError, OSError, zipfile.BadZipFile, EOFError) as exc:
        raise BadInputError(f"{path}: cannot read predictions ({exc})") from exc
    arr = np.asarray(arr)
    if arr.ndim == 4 and arr.shape[1] in (1, 2):
        arr = arr[:, 0]
    if arr.ndim == 2:  # one map (undemon-infer's STEM_depth.npy)
        arr = arr[None]
    if arr.ndim != 3:
        raise BadInputError(f"{path}: expected [N, H, W] maps, got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.floating):
        raise BadInputError(f"{path}: expected floating-point maps, got {arr.dtype}")
    return arr.astype(np.float32, copy=False), kind


def disparity_to_depth(disp: np.ndarray, sample: DepthSample) -> tuple[np.ndarray, np.ndarray]:
    """(depth [H, W] metres, disparity [H, W] pixels) at the sample's size from a fraction-of-width map.

    disp: [h, w] disparity as a fraction of width at any resolution; resized (bilinear) to W x H,
    then depth = f_x b / (d W) (``undemon.disparity``): NaN where the disparity is not positive.
    """
    d = np.asarray(disp, dtype=np.float32)
    if d.shape != (sample.height, sample.width):
        d = cv2.resize(d, (sample.width, sample.height), interpolation=cv2.INTER_LINEAR)
    disp_px = (d * np.float32(sample.width)).astype(np.float32)
    return depth_from_disparity_px(disp_px, sample.fx, sample.baseline), disp_px
