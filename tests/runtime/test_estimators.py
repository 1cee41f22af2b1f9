"""runtime/estimators.py on the job runner: the motion of a sequence by each method, one pose per
frame in order, and a new sink for it is one class (the bundled model, the sample sequence)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import undemon.runtime as ud
from undemon.errors import BadInputError
from undemon.formats.poses import read_kitti_poses
from undemon.runtime.bundle import ModelBundle
from undemon.runtime.depth import DepthEstimator
from undemon.runtime.estimators import DepthFrames, MotionFrames, MotionResult
from undemon.runtime.inputs import open_sequence
from undemon.runtime.motion import PoseNetSource
from undemon.runtime.odometry_job import run_odometry, run_odometry_job
from undemon.runtime.sources import CameraRule, Frame, FrameList

ROOT = Path(__file__).resolve().parents[2]
SEQUENCE = ROOT / "samples" / "sequence"


@pytest.fixture(scope="module")
def bundle() -> ModelBundle:
    return ModelBundle.load(None, need=("pose", "disp"), backend="onnxruntime", precision="fp32", threads=1)


class PosesAndDepth:
    """A new sink: which frame each pose belongs to, and which frames came with a depth."""

    def __init__(self) -> None:
        self.indices: list[int] = []
        self.with_depth: list[str] = []
        self.ended = self.closed = 0

    def write(self, frame: Frame, result: MotionResult) -> None:
        self.indices += [p.index for p in result.poses]
        if result.depth is not None:
            assert result.depth.depth_m.shape == frame.image.shape[:2]  # at the frame's size
            self.with_depth.append(frame.name)

    def end(self, tail: MotionResult) -> None:
        self.indices += [p.index for p in tail.poses]
        self.ended += 1

    def close(self) -> None:
        self.closed += 1


@pytest.mark.parametrize("method", ["network", "auto"])
def test_every_method_gives_one_pose_per_frame_in_order_to_a_new_sink(bundle: ModelBundle, method: str,
                                                                      tmp_path: Path) -> None:
    seq = open_sequence(SEQUENCE)
    sink = PosesAndDepth()
    motion = MotionFrames(PoseNetSource(bundle), method, DepthEstimator(bundle), depth_results=True)
    summary = run_odometry(seq.frame_source, motion, [sink])
    assert sink.indices == list(range(seq.length)) and summary.images == seq.length
    assert sink.with_depth == [f.stem for f in seq.files] and (sink.ended, sink.closed) == (1, 1)
    run_odometry_job(open_sequence(SEQUENCE), tmp_path, PoseNetSource(bundle), depth=DepthEstimator(bundle),
                     method=method)  # the command's job: the same poses in its file
    model = ud.Model.load(backend="onnxruntime", precision="fp32", threads=1)
    np.testing.assert_allclose(read_kitti_poses(tmp_path / "poses_kitti.txt"),
                               model.odometry(SEQUENCE, method=method).poses, atol=1e-8)


def test_the_api_takes_a_list_of_arrays_and_paths_as_the_folder(bundle: ModelBundle) -> None:
    files = sorted((SEQUENCE / "image_2").glob("*.png"))[:5]
    model = ud.Model.load(backend="onnxruntime", precision="fp32", threads=1)
    mixed = [ud.read_image(f) if i % 2 else f for i, f in enumerate(files)]
    traj = model.odometry(mixed, method="network")
    assert traj.names == ("000000", "1", "000002", "3", "000004")
    np.testing.assert_allclose(traj.poses, model.odometry(files, method="network").poses, atol=1e-12)


def test_too_few_frames_are_refused_at_the_end_naming_the_sequence(bundle: ModelBundle) -> None:
    files = sorted((SEQUENCE / "image_2").glob("*.png"))[:2]
    motion = MotionFrames(PoseNetSource(bundle), "network", sequence_name="two frames")
    with pytest.raises(BadInputError, match="two frames"):
        run_odometry(FrameList(files), motion, [PosesAndDepth()])


def test_depth_frames_give_the_estimators_depth(bundle: ModelBundle) -> None:
    image = ud.read_image(ROOT / "samples" / "street.png")
    estimator = DepthEstimator(bundle)
    frames = DepthFrames(estimator)
    frame = next(FrameList([image]).frames(CameraRule(None, estimator.metadata.camera)))
    h, w = image.shape[:2]
    camera = frame.camera.at(w, h)
    result = frames.result(frames.run(frame, frames.network_input(image, name="street"), camera), w, h, camera)
    np.testing.assert_array_equal(result.depth_m, estimator(image, camera).depth_m)
    assert frames.finish() is None


def test_a_geometric_method_needs_the_depth_network(bundle: ModelBundle) -> None:
    with pytest.raises(ValueError, match="need a depth estimator"):
        MotionFrames(PoseNetSource(bundle), "geometric")
