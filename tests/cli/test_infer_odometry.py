"""`undemon-infer odometry` end to end on a synthetic KITTI-layout sequence, and the chaining
with known relative poses (the composition order) through the same code path the CLI runs."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from undemon.cli.infer import main
from undemon.eval.kitti_devkit import trajectory_distances
from undemon.formats import read_kitti_poses, read_tum
from undemon.runtime.inputs import open_sequence
from undemon.runtime.odometry import chain_trajectory
from undemon.runtime.odometry_job import run_odometry_job
from undemon.runtime.transforms import invert_transform
from undemon.snippet import target_index

FRAMES = 8


def _run(*args: object) -> object:
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture(scope="module")
def sequence(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """(sequence folder, ground-truth poses file) of a synthetic drive in the KITTI odometry layout."""
    from undemon.data.synth import generate

    root = tmp_path_factory.mktemp("synth")
    generate(root, layout="odometry", sequences=1, frames=FRAMES, height=128, width=256, seed=3)
    seq = root / "sequences" / "00"
    assert len(list((seq / "image_2").glob("*.png"))) == FRAMES and (seq / "calib.txt").is_file()
    (seq / "times.txt").write_text("".join(f"{0.1036 * i:.6e}\n" for i in range(FRAMES)))  # not 10 Hz
    return seq, root / "poses" / "00.txt"


class KnownPoses:
    """Pose source answering every window with the ground truth's T_{target->source}."""

    def __init__(self, gt: np.ndarray, snippet: int = 3, stop_at: int | None = None) -> None:
        self.gt, self.snippet, self.target_index = gt, snippet, target_index(snippet)
        self.count, self.stop_at = 0, stop_at

    def prepare(self, frame: np.ndarray) -> int:
        assert frame.ndim == 3  # the real frames flow through
        if self.count == self.stop_at:
            raise KeyboardInterrupt
        self.count += 1
        return self.count - 1

    def relative_poses(self, window: Sequence[int]) -> np.ndarray:
        t = window[self.target_index]
        return np.array([invert_transform(self.gt[s]) @ self.gt[t] for i, s in enumerate(window)
                         if i != self.target_index])


def test_one_pose_per_frame_with_all_outputs(sequence: tuple[Path, Path], tiny_model_dir: Path,
                                             tmp_path: Path) -> None:
    seq, gt_file = sequence
    out = tmp_path / "run"
    res = _run("odometry", seq, "--out", out, "--model", tiny_model_dir, "--gt", gt_file, "--depth",
               "--map", out / "map.ply", "--voxel", 0.5)
    assert res.exit_code == 0, res.output
    assert f"odometry: {FRAMES} frames" in res.output and "camera: calibration file" in res.output
    poses = read_kitti_poses(out / "poses_kitti.txt")
    assert poses.shape == (FRAMES, 4, 4) and np.isfinite(poses).all()
    np.testing.assert_allclose(poses[0], np.eye(4), atol=1e-12)
    np.testing.assert_allclose(poses[:, :3, :3] @ np.swapaxes(poses[:, :3, :3], 1, 2),
                               np.tile(np.eye(3), (FRAMES, 1, 1)), atol=1e-7)  # rotations
    stamps, tum = read_tum(out / "poses_tum.txt")
    np.testing.assert_allclose(stamps, 0.1036 * np.arange(FRAMES), atol=1e-9)  # from times.txt
    np.testing.assert_allclose(tum[:, :3, 3], poses[:, :3, 3], atol=1e-8)
    plot = cv2.imread(str(out / "trajectory.png"))
    assert plot is not None and plot.shape[0] >= 400
    green = (plot[:, :, 1] > 120) & (plot[:, :, 0] < 100) & (plot[:, :, 2] < 100)
    assert green.sum() > 50  # the ground truth is drawn
    for i in range(FRAMES):
        assert np.load(out / "depth" / f"{i:06d}_depth.npy").shape == (128, 256)
    header = (out / "map.ply").read_bytes().split(b"end_header\n")[0].decode()
    assert "element vertex" in header and int(header.split("element vertex ")[1].split()[0]) > 0
    assert not list(out.rglob("*.partial"))
    gt_len = float(trajectory_distances(read_kitti_poses(gt_file)[:FRAMES])[-1])
    est_len = float(trajectory_distances(poses)[-1])
    assert f"ground truth {gt_len:.2f} m over the same {FRAMES} frames ({100 * (est_len / gt_len - 1):+.0f}%)" \
        in res.output
    assert "step correlation" in res.output and "ATE (SE3-aligned)" in res.output


def test_depth_beside_the_poses_does_not_change_them(sequence: tuple[Path, Path], tiny_model_dir: Path,
                                                     tmp_path: Path) -> None:
    """With --depth the pose network reuses the depth network's input when both take the same size
    (one resize per frame); the poses are those of a pose-only run, to the last written digit."""
    from undemon.runtime.bundle import ModelBundle

    bundle = ModelBundle.load(tiny_model_dir)
    assert (bundle.disp.metadata.input_height, bundle.disp.metadata.input_width) == \
        (bundle.pose.metadata.input_height, bundle.pose.metadata.input_width)  # the shared path is taken
    seq, _ = sequence
    for name, extra in (("alone", ()), ("with_depth", ("--depth",))):
        res = _run("odometry", seq, "--out", tmp_path / name, "--model", tiny_model_dir, "--threads", 1,
                   "--method", "network", *extra)
        assert res.exit_code == 0, res.output
    assert (tmp_path / "alone" / "poses_kitti.txt").read_text() == \
        (tmp_path / "with_depth" / "poses_kitti.txt").read_text()
    assert len(list((tmp_path / "with_depth" / "depth").glob("*_depth.npy"))) == FRAMES


def test_known_relative_poses_reproduce_ground_truth(sequence: tuple[Path, Path], tmp_path: Path) -> None:
    seq, gt_file = sequence
    gt = read_kitti_poses(gt_file)
    frames = list(open_sequence(seq))
    exact = np.array(list(chain_trajectory(KnownPoses(gt), frames)))
    np.testing.assert_allclose(exact, gt, rtol=0, atol=1e-9)  # the composition order
    summary = run_odometry_job(open_sequence(seq), tmp_path, KnownPoses(gt))
    assert summary.frames == FRAMES
    written = read_kitti_poses(tmp_path / "poses_kitti.txt")
    np.testing.assert_allclose(written, gt, rtol=0, atol=1e-7)  # through the text file (10 digits)
    assert summary.path_length_m == pytest.approx(np.linalg.norm(np.diff(gt[:, :3, 3], axis=0), axis=1).sum())


def test_interrupted_run_keeps_the_poses_so_far(sequence: tuple[Path, Path], tmp_path: Path) -> None:
    seq, gt_file = sequence
    gt = read_kitti_poses(gt_file)
    with pytest.raises(KeyboardInterrupt):
        run_odometry_job(open_sequence(seq), tmp_path, KnownPoses(gt, stop_at=5))
    kept = read_kitti_poses(tmp_path / "poses_kitti.txt.partial")  # frames 0..4 were determined before the stop
    assert len(kept) == 5
    np.testing.assert_allclose(kept, gt[:5], atol=1e-7)
    assert not (tmp_path / "poses_kitti.txt").exists()


def test_folder_of_frames_video_and_bad_sequences(sequence: tuple[Path, Path], tiny_model_dir: Path,
                                                  tmp_path: Path) -> None:
    seq, _ = sequence
    frames = tmp_path / "frames"
    frames.mkdir()
    for i, f in enumerate(sorted((seq / "image_2").iterdir())[:5]):
        (frames / f"frame{i * 5}.png").write_bytes(f.read_bytes())  # natural sort: frame5 < frame10
    res = _run("odometry", frames, "--out", tmp_path / "o1", "--model", tiny_model_dir)
    assert res.exit_code == 0, res.output
    stamps, _ = read_tum(tmp_path / "o1" / "poses_tum.txt")
    np.testing.assert_allclose(stamps, np.arange(5) / 10)  # no times.txt: 10 Hz
    video = tmp_path / "drive.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 5, (256, 128))
    for f in sorted((seq / "image_2").iterdir())[:4]:
        writer.write(cv2.imread(str(f)))
    writer.release()
    res = _run("odometry", video, "--out", tmp_path / "o2", "--model", tiny_model_dir)
    assert res.exit_code == 0, res.output
    assert len(read_kitti_poses(tmp_path / "o2" / "poses_kitti.txt")) == 4
    short = tmp_path / "short"
    short.mkdir()
    for f in sorted((seq / "image_2").iterdir())[:2]:
        (short / f.name).write_bytes(f.read_bytes())
    res = _run("odometry", short, "--out", tmp_path / "o3", "--model", tiny_model_dir)
    assert res.exit_code == 2 and f"error: {short}: 2 frames: the pose model needs at least 3" in res.output
    mixed = tmp_path / "mixed"
    mixed.mkdir()
    for f in sorted((seq / "image_2").iterdir())[:3]:
        (mixed / f.name).write_bytes(f.read_bytes())
    cv2.imwrite(str(mixed / "000003.png"), np.zeros((64, 64, 3), np.uint8))
    res = _run("odometry", mixed, "--out", tmp_path / "o4", "--model", tiny_model_dir)
    assert res.exit_code == 2 and f"{mixed / '000003.png'}: frame is 64x64" in res.output
    res = _run("odometry", tmp_path / "nothing", "--out", tmp_path / "o5", "--model", tiny_model_dir)
    assert res.exit_code == 2 and "sequence folder not found" in res.output
    res = _run("odometry", frames, "--out", tmp_path / "o6", "--model", tiny_model_dir / "disp.onnx")
    assert res.exit_code == 2 and "is the depth model" in res.output


@pytest.mark.parametrize("count", [1, 2])
@pytest.mark.parametrize("extra", [[], ["--depth"]])
def test_too_few_frames_are_refused_in_one_line_before_any_output(sequence: tuple[Path, Path], tiny_model_dir: Path,
                                                                  tmp_path: Path, count: int,
                                                                  extra: list[str]) -> None:
    """Fewer frames than the pose model's snippet (3, from its metadata): one line naming the
    folder, exit 2, and no output folder (no .partial files, no trajectory)."""
    seq, _ = sequence
    short = tmp_path / "short"
    (short / "image_2").mkdir(parents=True)
    for f in sorted((seq / "image_2").iterdir())[:count]:
        (short / "image_2" / f.name).write_bytes(f.read_bytes())
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["odometry", str(short), "--out", str(out), "--model", str(tiny_model_dir), *extra])
    assert res.exit_code == 2, res.output
    noun = "frame" if count == 1 else "frames"
    assert res.stderr.splitlines()[1:] == [f"error: {short}: {count} {noun}: the pose model needs at least 3"]
    assert "stopped early" not in res.output and not out.exists()


def test_ground_truth_with_another_frame_count_is_refused_before_any_work(sequence: tuple[Path, Path],
                                                                          tmp_path: Path) -> None:
    """--gt must list the sequence's frames, as undemon-eval pose requires; the count is checked
    before the model is opened (here: a model folder that does not exist) and before --out exists."""
    from cli_checks import one_line_error

    seq, gt_file = sequence
    lines = gt_file.read_text().splitlines(keepends=True)
    for name, kept in (("fewer", lines[:-2]), ("more", lines + lines[-1:])):
        gt = tmp_path / f"{name}.txt"
        gt.write_text("".join(kept))
        res = _run("odometry", seq, "--out", tmp_path / name, "--model", tmp_path / "no_model", "--gt", gt)
        one_line_error(res, 2, f"{gt}: {len(kept)} poses, but {seq} has {FRAMES} frames")
        assert not (tmp_path / name).exists()


def test_the_comparison_with_ground_truth_needs_the_same_frames() -> None:
    """The summary's figures against hand-derived values; another frame count is refused."""
    from undemon.errors import BadInputError
    from undemon.eval.pose_metrics import ground_truth_comparison

    gt = np.tile(np.eye(4), (4, 1, 1))
    gt[:, 2, 3] = [0.0, 1.0, 3.0, 4.0]  # steps 1, 2, 1
    pred = gt.copy()
    pred[:, 2, 3] = [0.0, 2.0, 6.0, 8.0]  # twice as far, steps 2, 4, 2
    c = ground_truth_comparison(gt, pred)
    assert c["frames"] == 4 and c["gt_length_m"] == pytest.approx(4.0) and c["length_m"] == pytest.approx(8.0)
    assert c["length_ratio"] == pytest.approx(2.0) and c["step_corr"] == pytest.approx(1.0)
    # SE3 alignment cannot scale: the best fit leaves |z - mean| residuals of the doubled path
    offsets = (pred[:, 2, 3] - pred[:, 2, 3].mean()) - (gt[:, 2, 3] - gt[:, 2, 3].mean())
    assert c["ate_se3_rmse_m"] == pytest.approx(float(np.sqrt(np.mean(offsets ** 2))))
    with pytest.raises(BadInputError, match="gt.txt: 4 poses, but p.txt has 3 frames"):
        ground_truth_comparison(gt, pred[:3], "gt.txt", "p.txt")


def test_the_summary_says_when_the_ground_truth_speed_barely_varies() -> None:
    """The one-line summary keeps the step correlation and says when the ground truth's steps vary
    by under 5% (so that a prediction's own step noise is what the correlation measures)."""
    from undemon.cli.infer import _against_ground_truth

    def drive(steps: list[float]) -> np.ndarray:
        poses = np.tile(np.eye(4), (len(steps) + 1, 1, 1))
        poses[:, 2, 3] = np.concatenate([[0.0], np.cumsum(steps)])
        return poses

    pred = drive([0.5, 0.7, 0.6, 0.6])
    line = _against_ground_truth(pred, drive([0.60, 0.61, 0.59, 0.60]), Path("p.txt"), Path("gt.txt"))
    assert "step correlation 0.50 (the ground truth's speed varies by only 1.2%: little to follow)," in line
    line = _against_ground_truth(pred, drive([0.4, 0.8, 0.6, 0.6]), Path("p.txt"), Path("gt.txt"))
    assert "step correlation 1.00, ATE" in line and "little to follow" not in line


def test_mirror_average_and_both_directions(sequence: tuple[Path, Path], tiny_model_dir: Path,
                                            tmp_path: Path) -> None:
    """The flags run the pose network on mirrored windows and average each step's two estimates:
    the written poses are those of the runtime's pieces put together by hand."""
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.image import read_image
    from undemon.runtime.motion import PoseNetSource

    seq, _ = sequence
    res = _run("odometry", seq, "--out", tmp_path / "both", "--model", tiny_model_dir, "--mirror-average",
               "--both-directions", "--backend", "onnxruntime", "--method", "network")
    assert res.exit_code == 0, res.output
    written = read_kitti_poses(tmp_path / "both" / "poses_kitti.txt")
    source = PoseNetSource(ModelBundle.load(tiny_model_dir, need=("pose",), backend="onnxruntime"),
                           mirror_average=True)
    frames = [read_image(p) for p in sorted((seq / "image_2").glob("*.png"))]
    expected = np.array(list(chain_trajectory(source, frames, both_directions=True)))
    np.testing.assert_allclose(written, expected, atol=1e-6)
    plain = _run("odometry", seq, "--out", tmp_path / "plain", "--model", tiny_model_dir, "--backend", "onnxruntime",
                 "--method", "network")
    assert plain.exit_code == 0
    assert not np.allclose(read_kitti_poses(tmp_path / "plain" / "poses_kitti.txt"), written, atol=1e-5)


@pytest.mark.parametrize("method", ["network", "geometric", "auto"])
def test_each_method_runs_and_says_which_gave_the_steps(method: str, sequence: tuple[Path, Path],
                                                       tmp_path: Path) -> None:
    """The bundled model on the synthetic drive: every method writes one pose per frame, logs a
    "steps:" line naming what gave them, and the geometric methods follow the drive's length."""
    seq, gt_file = sequence
    res = _run("odometry", seq, "--out", tmp_path / method, "--gt", gt_file, "--method", method)
    assert res.exit_code == 0, res.output
    poses = read_kitti_poses(tmp_path / method / "poses_kitti.txt")
    assert poses.shape == (FRAMES, 4, 4) and np.isfinite(poses).all()
    steps = [line for line in res.output.splitlines() if line.startswith("steps: ")]
    wanted = {"network": f"steps: pose network {FRAMES - 1}",
              "geometric": "steps: geometric ", "auto": "steps: geometric "}[method]
    assert len(steps) == 1 and steps[0].startswith(wanted), res.output
    if method != "network":
        fallback = "pose network" if method == "auto" else "previous step repeated"
        assert fallback in steps[0], steps[0]
        gt_len = float(trajectory_distances(read_kitti_poses(gt_file)[:FRAMES])[-1])
        assert abs(float(trajectory_distances(poses)[-1]) / gt_len - 1) < 0.1


def test_a_bad_method_is_one_line(sequence: tuple[Path, Path], tmp_path: Path) -> None:
    seq, _ = sequence
    res = _run("odometry", seq, "--out", tmp_path / "bad", "--method", "optical")
    assert res.exit_code == 2
    assert res.output.strip().count("\n") == 0 and res.output.startswith("error: invalid value for '--method'")
    assert "'auto', 'network', 'geometric'" in res.output and "Traceback" not in res.output
    assert not (tmp_path / "bad").exists()
    help_text = _run("odometry", "--help").output
    assert "--method [auto|network|geometric]" in help_text and "[default: auto]" in help_text
