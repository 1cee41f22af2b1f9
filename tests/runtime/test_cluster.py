"""The parts of a cluster run, without a cluster: a batch of inputs -> one outcome per input (the
files of a local run, byte for byte), the actor's rows, the manifest, --resume's test of a
complete input, the pool's arithmetic and the watch of the head. (The runs on a real cluster:
tests/cli/test_infer_cluster.py.)"""

from __future__ import annotations

import importlib.util
import shutil
import socket
import threading
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from tree_digest import tree_digest
from undemon.atomic import is_temp_file
from undemon.errors import BadInputError
from undemon.formats.prediction_source import SOURCES_DIR, write_source
from undemon.runtime.cluster import (
    Cluster,
    DepthTask,
    HeadWatch,
    SequenceManifest,
    SequenceOutcome,
    batch_size,
    pool_size,
)
from undemon.runtime.input_batch import run_input_batch
from undemon.runtime.manifest import (
    COLUMNS,
    check_manifest_kind,
    completed_outputs,
    manifest_kind,
    read_manifest,
    write_manifest,
)
from undemon.runtime.sources import InputItem

HAS_ARROW = importlib.util.find_spec("pyarrow") is not None
needs_arrow = pytest.mark.skipif(not HAS_ARROW, reason="pyarrow is not installed (it comes with pip install "
                                                       "\".[cluster]\")")
SAMPLE = Path(__file__).resolve().parents[2] / "samples" / "street.png"
SAVE = ("npy", "depth16", "color")


@pytest.fixture(scope="module")
def estimator():  # a DepthEstimator
    from undemon.runtime.bundle import ModelBundle
    from undemon.runtime.depth import DepthEstimator

    return DepthEstimator(ModelBundle.load(None, need=("disp",), threads=1))


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> list[InputItem]:
    """Four images (two crops of the sample, a noise PNG, a grey JPEG) and a truncated PNG third."""
    folder = tmp_path_factory.mktemp("inputs")
    street = cv2.imread(str(SAMPLE))
    rng = np.random.default_rng(1)
    cv2.imwrite(str(folder / "a.png"), street[:, :620])
    cv2.imwrite(str(folder / "b.png"), street[40:, 300:])
    (folder / "c.png").write_bytes((folder / "a.png").read_bytes()[:1500])
    cv2.imwrite(str(folder / "d.png"), rng.integers(0, 256, (96, 200, 3), dtype=np.uint8))
    cv2.imwrite(str(folder / "e.jpg"), cv2.cvtColor(street[::2, ::2], cv2.COLOR_BGR2GRAY))
    return [InputItem(folder / n) for n in ("a.png", "b.png", "c.png", "d.png", "e.jpg")]


def test_a_batch_writes_a_local_runs_files_and_one_outcome_per_input(estimator, inputs: list[InputItem],
                                                                      tmp_path: Path) -> None:
    from undemon.runtime.depth_job import run_depth_job

    local, batch = tmp_path / "local", tmp_path / "batch"
    run_depth_job(inputs, local, estimator, save=SAVE, skip_bad=True)
    result = run_input_batch(inputs, batch, estimator, save=SAVE)
    assert tree_digest(batch) == tree_digest(local)  # npy, png, jpg and the records
    assert [o.input for o in result.outcomes] == [str(i.path) for i in inputs]
    assert [o.status for o in result.outcomes] == ["done", "done", "failed", "done", "done"]
    bad = result.outcomes[2]
    assert bad.error.startswith(f"{inputs[2].path}: ") and "\n" not in bad.error
    assert bad.outputs == [] and bad.frames == 0 and bad.milliseconds == 0
    for outcome in result.outcomes[:2] + result.outcomes[3:]:
        stem = Path(outcome.input).stem
        assert outcome.outputs == [f"{stem}_depth.npy", f"{stem}_depth.png", f"{stem}_disp.jpg"]
        assert outcome.frames == 1 and outcome.milliseconds > 0 and outcome.error is None
    assert result.model_seconds > 0
    assert any(line.startswith("camera: ") for line in result.log)
    assert not any(line.startswith("skipped: ") for line in result.log)  # the outcomes say it


def test_a_batch_of_bad_inputs_only_fails_each_of_them(estimator, inputs: list[InputItem], tmp_path: Path) -> None:
    result = run_input_batch([inputs[2], InputItem(tmp_path / "missing.png")], tmp_path / "out", estimator)
    assert [o.status for o in result.outcomes] == ["failed", "failed"]
    assert "truncated" in result.outcomes[0].error or "PNG" in result.outcomes[0].error
    assert "missing.png" in result.outcomes[1].error
    assert not (tmp_path / "out").exists()


def test_a_video_is_one_input_with_every_frames_files(estimator, tmp_path: Path) -> None:
    video = tmp_path / "clip.avi"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"MJPG"), 10, (320, 128))
    for i in range(4):
        writer.write(np.roll(cv2.resize(cv2.imread(str(SAMPLE)), (320, 128)), 9 * i, axis=1))
    writer.release()
    item = InputItem(video, is_video=True)
    result = run_input_batch([item], tmp_path / "out", estimator, save=("npy",))
    (outcome,) = result.outcomes
    assert outcome.status == "done" and outcome.frames == 4
    assert outcome.outputs == [f"clip_{i:06d}_depth.npy" for i in range(4)]
    assert completed_outputs(item, tmp_path / "out", ("npy",)) == outcome.outputs
    assert completed_outputs(item, tmp_path / "out", ("npy", "color")) is None


def test_resume_counts_an_input_complete_only_with_every_file_and_its_own_record(tmp_path: Path) -> None:
    image = tmp_path / "in" / "frame.png"
    image.parent.mkdir()
    cv2.imwrite(str(image), np.zeros((8, 8, 3), np.uint8))
    out = tmp_path / "out"
    out.mkdir()
    item = InputItem(image)
    (out / "frame_depth.npy").write_bytes(b"x")
    assert completed_outputs(item, out, ("npy", "color")) is None  # the colour view is missing
    (out / "frame_disp.jpg").write_bytes(b"x")
    assert completed_outputs(item, out, ("npy", "color")) is None  # no record: the write was cut short
    other = tmp_path / "other" / "frame.png"
    other.parent.mkdir()
    shutil.copyfile(image, other)
    write_source(out, "frame", other)
    assert completed_outputs(item, out, ("npy", "color")) is None  # the record names another image
    write_source(out, "frame", image)
    assert completed_outputs(item, out, ("npy", "color")) == ["frame_depth.npy", "frame_disp.jpg"]
    (out / SOURCES_DIR / "frame.json").write_text("{not json")
    assert completed_outputs(item, out, ("npy", "color")) is None
    assert completed_outputs(InputItem(tmp_path / "gone.mp4", is_video=True), out, ("npy",)) is None


@needs_arrow
def test_a_sequence_counts_complete_only_when_done_with_every_listed_file(tmp_path: Path) -> None:
    out = tmp_path / "runs"
    seqs = [(tmp_path / "seqs" / n, out / n) for n in ("a", "b", "c")]
    manifest = SequenceManifest(out, seqs)
    assert manifest.earlier() == {}  # no manifest yet
    for _, folder in seqs:
        folder.mkdir(parents=True)
        (folder / "poses_kitti.txt").write_text("1 0 0 0 0 1 0 0 0 0 1 0\n" * 3)
    manifest.add(SequenceOutcome(str(seqs[0][0]), str(seqs[0][1]), milliseconds=5.0, frames=3))
    manifest.add(SequenceOutcome(str(seqs[2][0]), str(seqs[2][1]), "failed", "c: no frames", 2))
    manifest.add(SequenceOutcome(str(seqs[1][0]), str(seqs[1][1]), frames=3))
    rows = read_manifest(out / "manifest.parquet")
    assert [Path(r["input"]).name for r in rows] == ["a", "b", "c"]  # the sequences' order, not the finishing one
    assert rows[0]["outputs"] == ["a/poses_kitti.txt"] and rows[2]["outputs"] == [] and rows[0]["frames"] == 3
    assert set(manifest.earlier()) == {str(seqs[0][0].resolve()), str(seqs[1][0].resolve())}  # c failed
    (seqs[1][1] / "poses_kitti.txt").unlink()
    assert set(manifest.earlier()) == {str(seqs[0][0].resolve())}  # b lost a file it listed
    assert manifest_kind(out / "manifest.parquet") == "odometry"


@needs_arrow
def test_a_run_of_the_other_kind_is_refused_a_folder_with_a_manifest(tmp_path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    assert manifest_kind(tmp_path / "manifest.parquet") is None
    check_manifest_kind(tmp_path, "odometry")  # no manifest: either kind may start
    row = {"input": "a.png", "outputs": ["a_depth.npy"], "status": "done", "milliseconds": 3.0, "frames": 1,
           "backend": "openvino", "precision": "fp32"}
    write_manifest(tmp_path / "manifest.parquet", [row], "depth")
    before = (tmp_path / "manifest.parquet").read_bytes()
    check_manifest_kind(tmp_path, "depth")
    with pytest.raises(BadInputError, match=r"manifest.parquet is the manifest of a depth run: give this odometry "
                                            r"run another --out folder"):
        check_manifest_kind(tmp_path, "odometry")
    assert (tmp_path / "manifest.parquet").read_bytes() == before
    for rows, kind in (([row], "depth"), ([{**row, "backend": None, "precision": None}], "odometry")):
        pq.write_table(pa.Table.from_pylist([{c: r.get(c) for c in COLUMNS} for r in rows]), tmp_path / "old.parquet")
        assert manifest_kind(tmp_path / "old.parquet") == kind  # written without the metadata: read by its rows


@needs_arrow
def test_the_manifest_is_parquet_with_its_columns_written_atomically(tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    rows = [{"input": "a.png", "outputs": ["a_depth.npy"], "status": "done", "error": None, "milliseconds": 12.5,
             "frames": 1, "backend": "onnxruntime", "precision": "fp32", "index": 0, "log": ["ignored"]},
            {"input": "b.png", "outputs": [], "status": "failed", "error": "b.png: not an image", "milliseconds": 0.0,
             "frames": 0, "backend": "onnxruntime", "precision": "fp32"},
            {"input": "c.png", "outputs": ["c_depth.npy"], "status": "skipped", "milliseconds": 0.0, "frames": 1}]
    path = tmp_path / "out" / "manifest.parquet"
    write_manifest(path, rows, "depth")
    assert tuple(pq.read_schema(path).names) == COLUMNS and manifest_kind(path) == "depth"
    back = read_manifest(path)
    assert back[0] == {c: rows[0][c] for c in COLUMNS}
    assert back[1]["error"] == "b.png: not an image" and back[2]["backend"] is None and back[2]["error"] is None
    assert [p.name for p in path.parent.iterdir()] == ["manifest.parquet"]  # no temporary file left
    path.write_bytes(b"not parquet")
    with pytest.raises(BadInputError, match="not a readable manifest"):
        read_manifest(path)
    assert not any(is_temp_file(p) for p in path.parent.iterdir())


@needs_arrow
def test_the_actor_gives_one_row_per_input_and_stops_the_run_on_a_model_it_cannot_load(
        inputs: list[InputItem], tmp_path: Path) -> None:
    import pyarrow as pa

    from undemon.runtime.cluster import DepthActor

    batch = pa.Table.from_pylist([{"index": i, "input": str(item.path), "video": False}
                                  for i, item in enumerate(inputs[:3])])
    rows = DepthActor(DepthTask(str(tmp_path / "out"), ("npy",)))(batch).to_pylist()
    assert [r["status"] for r in rows] == ["done", "done", "failed"] and [r["index"] for r in rows] == [0, 1, 2]
    assert all(r["exit_code"] == 0 and r["backend"] and r["precision"] for r in rows)
    assert rows[0]["describe"].startswith("backend: ") and rows[0]["model_ms"] > 0 and rows[1]["describe"] is None
    rows = DepthActor(DepthTask(str(tmp_path / "out2"), ("npy",), model=str(tmp_path / "nowhere")))(batch).to_pylist()
    assert {r["exit_code"] for r in rows} == {2} and all("model folder not found" in r["error"] for r in rows)


def test_the_pool_fits_the_cluster_and_batches_even_out_the_work() -> None:
    assert pool_size(8, 1) == 8 and pool_size(8, 3) == 2 and pool_size(1, 4) == 1
    assert pool_size(8, 2, actors=4) == 4
    with pytest.raises(BadInputError, match="needs 10 CPUs; the cluster has 8"):
        pool_size(8, 2, actors=5)
    assert batch_size(20, 2) == 1 and batch_size(1000, 2) == 32 and batch_size(1, 8) == 1
    assert batch_size(1_000_000, 8) == 64  # the largest call


def test_the_head_watch_reports_a_head_that_stops_answering(monkeypatch: pytest.MonkeyPatch) -> None:
    import undemon.runtime.cluster as cluster_module

    monkeypatch.setattr(cluster_module, "HEAD_CHECK_S", 0.05)
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    port = server.getsockname()[1]
    messages: list[str] = []
    lost = threading.Event()
    head = Cluster(f"127.0.0.1:{port}", 2, 1, started_here=False)
    with HeadWatch(head, lambda m: (messages.append(m), lost.set())):
        time.sleep(0.5)
        assert not messages  # it answers
        server.close()
        assert lost.wait(10)
    assert messages == [f"lost the Ray cluster at 127.0.0.1:{port}: its head does not answer (Connection refused); "
                        "rerun with --resume to finish"]
    with HeadWatch(Cluster(f"127.0.0.1:{port}", 2, 1, started_here=True), messages.append):
        time.sleep(0.3)  # a cluster started here ends with this process: nothing to watch
    assert len(messages) == 1
