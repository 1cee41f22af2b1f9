"""``undemon-infer depth --ray`` and ``odometry --ray`` on a real Ray cluster on this machine.

A head and a second node (``ray start``, one CPU each, loopback only, their own token and session
folder: tests/helpers/ray_cluster.py) run real ``undemon-infer`` processes: their files equal a
local run's byte for byte; a worker killed mid-run, a run stopped and resumed, a bad input among
good ones and the head gone mid-run each end as the help says. Every process has a time limit.
"""

from __future__ import annotations

import importlib.util
import os
import secrets
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest

from import_blocker import blocking_env
from ray_cluster import RayCluster
from tree_digest import tree_digest
from undemon.atomic import is_temp_file
from undemon.formats.prediction_source import SOURCES_DIR
from undemon.runtime.sources import Inputs

HAS_RAY = importlib.util.find_spec("ray") is not None
needs_ray = pytest.mark.skipif(not HAS_RAY, reason="ray is not installed (pip install \".[cluster]\")")
SAMPLE = Path(__file__).resolve().parents[2] / "samples" / "street.png"
INFER = [sys.executable, "-m", "undemon.cli.infer"]
SAVE = "npy,depth16,color"
#: seconds any one undemon-infer process may take here
RUN_TIMEOUT_S = 300
#: inputs of the runs that are stopped in their middle
MANY = 200


def _street_crops(folder: Path, n: int, scale: float = 1.0) -> list[Path]:
    """``n`` PNGs made from samples/street.png (shifted, some flipped; ``scale`` of its 1242x375)."""
    folder.mkdir(parents=True, exist_ok=True)
    street = cv2.imread(str(SAMPLE))
    if scale != 1.0:
        street = cv2.resize(street, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    paths = []
    for i in range(n):
        image = np.roll(street, 11 * i, axis=1)
        paths.append(folder / f"street_{i:04d}.png")
        cv2.imwrite(str(paths[-1]), image[:, ::-1] if i % 3 == 2 else image)
    return paths


def _synthetic(folder: Path) -> None:
    """Images of other sizes and kinds: a gradient JPEG, a grey PNG, a noise PNG."""
    rng = np.random.default_rng(0)
    ramp = np.tile(np.linspace(0, 255, 320, dtype=np.uint8), (160, 1))
    cv2.imwrite(str(folder / "ramp.jpg"), cv2.merge([ramp, ramp[::-1], np.full_like(ramp, 90)]),
                [cv2.IMWRITE_JPEG_QUALITY, 92])
    cv2.imwrite(str(folder / "grey.png"), cv2.resize(rng.integers(0, 256, (24, 64), dtype=np.uint8), (512, 192)))
    cv2.imwrite(str(folder / "noise.png"), rng.integers(0, 256, (200, 300, 3), dtype=np.uint8))


def _infer(cluster: RayCluster | None, *args: object, env: dict[str, str] | None = None,
           timeout: float = RUN_TIMEOUT_S) -> subprocess.CompletedProcess:
    environment = env or (cluster.env if cluster is not None else dict(os.environ))
    return subprocess.run([*INFER, *map(str, args)], env=environment, capture_output=True, text=True,
                          timeout=timeout)


def _manifest(out: Path) -> list[dict]:
    from undemon.runtime.manifest import read_manifest

    return read_manifest(out / "manifest.parquet")


def _visible(out: Path) -> set[str]:
    """The output files that are not hidden (no records, no temporary files)."""
    return {p.name for p in out.iterdir() if p.is_file() and not p.name.startswith(".")}


def _expected(stems: list[str]) -> set[str]:
    return {f"{s}{suffix}" for s in stems for suffix in ("_depth.npy", "_depth.png", "_disp.jpg")}


def _one_error_line(stderr: str, *needles: str) -> str:
    errors = [ln for ln in stderr.splitlines() if ln.startswith("error:")]
    assert len(errors) == 1 and "Traceback" not in stderr, stderr
    for needle in needles:
        assert needle in errors[0], (needle, errors[0])
    return errors[0]


@pytest.fixture(scope="module")
def cluster() -> RayCluster:
    """A head and one more node, one CPU each, for this module's tests."""
    if not HAS_RAY:
        pytest.skip("ray is not installed (pip install \".[cluster]\")")
    ray_cluster = RayCluster.start(nodes=2)
    yield ray_cluster
    ray_cluster.stop()


@pytest.fixture(scope="module")
def twenty(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """17 street crops (two sizes) and 3 synthetic images."""
    folder = tmp_path_factory.mktemp("twenty")
    _street_crops(folder, 12)
    for i, path in enumerate(_street_crops(folder / "small", 5, 0.5)):
        path.rename(folder / f"half_{i}.png")
    (folder / "small").rmdir()
    _synthetic(folder)
    return folder


@pytest.fixture(scope="module")
def many(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``MANY`` half-size street crops: a run long enough to be stopped in its middle."""
    folder = tmp_path_factory.mktemp("many")
    _street_crops(folder, MANY, 0.5)
    return folder


def _records(out: Path) -> int:
    """Inputs whose outputs are complete in ``out`` (their records)."""
    return len(list((out / SOURCES_DIR).glob("*.json"))) if (out / SOURCES_DIR).is_dir() else 0


def _wait_for_outputs(out: Path, count: int, proc: subprocess.Popen, timeout: float = 240) -> None:
    """Until ``out`` holds ``count`` records, while ``proc`` runs."""
    deadline = time.monotonic() + timeout
    while _records(out) < count:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no outputs in time"
        time.sleep(0.05)


@needs_ray
@pytest.mark.slow
def test_cluster_outputs_equal_a_local_run_byte_for_byte(cluster: RayCluster, twenty: Path, tmp_path: Path) -> None:
    local, remote = tmp_path / "local", tmp_path / "ray"
    res = _infer(None, "depth", twenty, "--out", local, "--save", SAVE, "--threads", "1")
    assert res.returncode == 0, res.stderr
    res = _infer(cluster, "depth", twenty, "--out", remote, "--save", SAVE, "--ray", cluster.address)
    assert res.returncode == 0, res.stderr
    kinds = ("ray: ", "backend: ", "camera: ", "depth: ")  # nothing of Ray's own on the terminal
    assert all(ln.startswith(kinds) for ln in res.stderr.splitlines()), res.stderr
    expected = tree_digest(local)
    got = tree_digest(remote)
    assert got.pop("manifest.parquet")
    assert got == expected  # npy, png, jpg and every record
    assert len([k for k in expected if k.startswith(SOURCES_DIR)]) == 20
    rows = _manifest(remote)
    assert [r["input"] for r in rows] == [str(i.path) for i in Inputs([twenty]).items()]  # input order
    assert {r["status"] for r in rows} == {"done"} and all(r["error"] is None for r in rows)
    assert all(r["milliseconds"] > 0 and r["backend"] and r["precision"] for r in rows)
    assert all(len(r["outputs"]) == 3 and all((remote / f).is_file() for f in r["outputs"]) for r in rows)
    line = res.stdout.strip().splitlines()[-1]
    assert line.startswith("depth: 20 images, mean ") and "2 actors: 20 done, 0 failed, 0 skipped" in line, line
    assert "ray: the Ray cluster at " in res.stderr and "2 nodes, 2 CPUs" in res.stderr, res.stderr


@needs_ray
@pytest.mark.slow
def test_a_worker_killed_mid_run_still_gives_every_input_once(cluster: RayCluster, many: Path,
                                                              tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = subprocess.Popen([*INFER, "depth", str(many), "--out", str(out), "--save", SAVE, "--ray", cluster.address],
                            env=cluster.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for_outputs(out, 5, proc)
        pids = cluster.actor_pids("DepthActor")
        assert pids, "no live actor found"
        os.kill(pids[0], signal.SIGKILL)
        done_at_kill = _records(out)
        stdout, stderr = proc.communicate(timeout=RUN_TIMEOUT_S)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    assert done_at_kill < MANY - 20, f"the run was nearly over ({done_at_kill} of {MANY}) when the worker died"
    assert _records(out) == MANY  # the run went on after the kill
    assert not [p for p in out.rglob("*") if is_temp_file(p)]  # the killed worker's unfinished write removed
    rows = _manifest(out)
    assert len(rows) == MANY and len({r["input"] for r in rows}) == MANY
    assert {r["status"] for r in rows} == {"done"}
    stems = [Path(r["input"]).stem for r in rows]
    assert {p for p in _visible(out) if not p.endswith(".parquet")} == _expected(stems)
    assert f"{MANY} done, 0 failed" in stdout, stdout


@needs_ray
@pytest.mark.slow
def test_resume_after_an_interrupted_run_does_only_the_rest(cluster: RayCluster, many: Path, tmp_path: Path) -> None:
    from undemon.runtime.manifest import completed_outputs

    out = tmp_path / "out"
    proc = subprocess.Popen([*INFER, "depth", str(many), "--out", str(out), "--save", SAVE, "--ray", cluster.address],
                            env=cluster.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        _wait_for_outputs(out, 10, proc)
        proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 143, stderr
    assert not (out / "manifest.parquet").exists()  # written when every input has its row
    deadline = time.monotonic() + 60  # the stopped job's actors end with it
    while cluster.actor_pids("DepthActor"):
        assert time.monotonic() < deadline, "the stopped run's actors are still alive"
        time.sleep(0.5)
    items = Inputs([many]).items()
    complete = sum(completed_outputs(i, out, ("npy", "depth16", "color")) is not None for i in items)
    assert 10 <= complete < MANY
    res = _infer(cluster, "depth", many, "--out", out, "--save", SAVE, "--ray", cluster.address, "--resume")
    assert res.returncode == 0, res.stderr
    rows = _manifest(out)
    assert len(rows) == MANY and len({r["input"] for r in rows}) == MANY
    skipped = [r for r in rows if r["status"] == "skipped"]
    assert len(skipped) == complete and sum(r["status"] == "done" for r in rows) == MANY - complete
    assert f"{MANY - complete} done, 0 failed, {complete} skipped" in res.stdout, res.stdout
    assert f"resume: {complete} inputs complete from an earlier run, {MANY - complete} to do" in res.stderr
    assert {p for p in _visible(out) if not p.endswith(".parquet")} == _expected([i.path.stem for i in items])
    reference = tmp_path / "reference"
    res = _infer(None, "depth", many, "--out", reference, "--save", SAVE, "--threads", "1")
    assert res.returncode == 0, res.stderr
    got = {k: v for k, v in tree_digest(out).items() if k != "manifest.parquet" and not is_temp_file(k)}
    assert got == tree_digest(reference)


@needs_ray
@pytest.mark.slow
def test_a_bad_input_is_a_failed_row_and_exit_2(cluster: RayCluster, tmp_path: Path) -> None:
    folder = tmp_path / "in"
    paths = _street_crops(folder, 10, 0.5)
    (folder / "street_0004b.png").write_bytes(paths[4].read_bytes()[:2000])  # truncated, in the middle
    out = tmp_path / "out"
    res = _infer(cluster, "depth", folder, "--out", out, "--ray", cluster.address)
    assert res.returncode == 2, res.stderr
    _one_error_line(res.stderr, "1 of 11 inputs failed", "street_0004b.png", "manifest.parquet")
    rows = _manifest(out)
    failed = [r for r in rows if r["status"] == "failed"]
    assert len(rows) == 11 and len(failed) == 1 and Path(failed[0]["input"]).name == "street_0004b.png"
    assert "truncated" in failed[0]["error"] and "\n" not in failed[0]["error"] and failed[0]["outputs"] == []
    assert all(r["status"] == "done" and r["error"] is None for r in rows if r is not failed[0])
    assert "10 done, 1 failed" in res.stdout and "; 1 failed (bad input)" in res.stdout, res.stdout
    res = _infer(cluster, "depth", folder, "--out", tmp_path / "skip", "--ray", cluster.address, "--skip-bad")
    assert res.returncode == 0 and "10 done, 1 failed" in res.stdout, res.stderr


@needs_ray
@pytest.mark.slow
def test_odometry_sequences_in_parallel_equal_local_runs(cluster: RayCluster, tmp_path: Path) -> None:
    sample = Path(__file__).resolve().parents[2] / "samples" / "sequence"
    seqs = [tmp_path / "seqs" / name for name in ("drive_a", "drive_b")]
    for seq in seqs:
        shutil.copytree(sample, seq)
    out = tmp_path / "runs"
    res = _infer(cluster, "odometry", *seqs, "--out", out, "--depth", "--ray", cluster.address)
    assert res.returncode == 0, res.stderr
    assert "odometry: 2 sequences: 2 done, 0 failed" in res.stdout, res.stdout
    for seq in seqs:
        local = tmp_path / "local" / seq.name
        ref = _infer(None, "odometry", seq, "--out", local, "--depth", "--threads", "1")
        assert ref.returncode == 0, ref.stderr
        assert tree_digest(out / seq.name) == tree_digest(local)
        assert f"poses in {out / seq.name / 'poses_kitti.txt'}" in res.stdout
    _resume_does_only_the_missing_sequence(cluster, seqs, out, tmp_path / "local")
    res = _infer(None, "odometry", *seqs, "--out", tmp_path / "x")
    assert res.returncode == 2
    _one_error_line(res.stderr, "2 sequences given", "--ray")


def _resume_does_only_the_missing_sequence(cluster: RayCluster, seqs: list[Path], out: Path, local: Path) -> None:
    """The manifest of a sequences run lists each with its files; --resume after one sequence's folder
    was lost runs that one only, and it ends as a local run of it."""
    rows = _manifest(out)
    assert [Path(r["input"]).name for r in rows] == [s.name for s in seqs]
    frames = len((out / seqs[0].name / "poses_kitti.txt").read_text().splitlines())
    for row, seq in zip(rows, seqs):
        assert row["status"] == "done" and row["error"] is None and row["frames"] == frames > 0
        assert f"{seq.name}/poses_kitti.txt" in row["outputs"] and f"{seq.name}/trajectory.png" in row["outputs"]
        assert all((out / name).is_file() for name in row["outputs"])
    kept = (out / seqs[0].name / "poses_kitti.txt").stat().st_mtime_ns
    shutil.rmtree(out / seqs[1].name)
    res = _infer(cluster, "odometry", *seqs, "--out", out, "--depth", "--ray", cluster.address, "--resume")
    assert res.returncode == 0, res.stderr
    assert "odometry: 2 sequences: 1 done, 0 failed, 1 skipped (complete before)" in res.stdout, res.stdout
    assert "resume: 1 sequence complete from an earlier run, 1 run" in res.stderr, res.stderr
    assert (out / seqs[0].name / "poses_kitti.txt").stat().st_mtime_ns == kept
    assert tree_digest(out / seqs[1].name) == tree_digest(local / seqs[1].name)
    assert [r["status"] for r in _manifest(out)] == ["skipped", "done"]


@needs_ray
@pytest.mark.slow
def test_the_head_gone_mid_run_is_one_line_and_a_non_zero_exit(many: Path, tmp_path: Path) -> None:
    head = RayCluster.start(nodes=1)
    try:
        out = tmp_path / "out"
        proc = subprocess.Popen([*INFER, "depth", str(many), "--out", str(out), "--ray", head.address],
                                env=head.env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            _wait_for_outputs(out, 3, proc)
            head.kill()
            start = time.monotonic()
            _, stderr = proc.communicate(timeout=60)
            waited = time.monotonic() - start
        finally:
            if proc.poll() is None:
                proc.kill()
    finally:
        head.stop()
    assert proc.returncode == 1, stderr
    line = _one_error_line(stderr, "lost the Ray cluster at ", f":{head.port}", "rerun with --resume to finish")
    assert [ln for ln in stderr.splitlines() if ln.strip()][-1] == line
    assert waited < 30


@needs_ray
@pytest.mark.slow
def test_ray_alone_starts_a_local_cluster_for_the_run_and_stops_it(tmp_path: Path) -> None:
    import tempfile

    folder = tmp_path / "in"
    _street_crops(folder, 4, 0.5)
    ray_tmp = Path(tempfile.mkdtemp(prefix="ura", dir="/tmp"))  # no cluster there: Ray's own /tmp/ray is not looked at
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    env.update(RAY_TMPDIR=str(ray_tmp), RAY_AUTH_TOKEN_PATH=str(ray_tmp / "token"), RAY_USAGE_STATS_ENABLED="0")
    (ray_tmp / "token").write_text(secrets.token_hex(32) + "\n")  # else Ray makes ~/.ray/auth_token
    leftover = RayCluster(ray_tmp, 0, env)
    try:
        res = _infer(None, "depth", folder, "--out", tmp_path / "out", "--ray", env=env)
        left = leftover.pids()
    finally:
        leftover.stop()
    assert res.returncode == 0, res.stderr
    assert "ray: a local Ray cluster started here (" in res.stderr and "4 done, 0 failed" in res.stdout, res.stderr
    local = tmp_path / "local"
    assert _infer(None, "depth", folder, "--out", local, "--threads", "1").returncode == 0
    got = tree_digest(tmp_path / "out")
    assert got.pop("manifest.parquet") and got == tree_digest(local)
    assert left == [], "the local cluster outlived the run"


def test_ray_missing_is_one_line_naming_the_extra(tmp_path: Path) -> None:
    env = blocking_env(tmp_path / "block", "ray")
    res = _infer(None, "depth", SAMPLE, "--out", tmp_path / "out", "--ray", env=env, timeout=120)
    assert res.returncode == 2
    _one_error_line(res.stderr, "--ray needs Ray Data", 'pip install ".[cluster]"')


def test_cluster_flags_without_ray_a_path_as_the_address_and_local_only_flags_are_one_line(tmp_path: Path) -> None:
    res = _infer(None, "depth", SAMPLE, "--out", tmp_path / "out", "--resume", timeout=120)
    assert res.returncode == 2
    _one_error_line(res.stderr, "--resume goes with --ray")
    res = _infer(None, "depth", "--ray", SAMPLE, "--out", tmp_path / "out", timeout=120)
    assert res.returncode == 2
    _one_error_line(res.stderr, "is not auto, HOST:PORT or ray://HOST:PORT")
    res = _infer(None, "depth", SAMPLE, "--out", tmp_path / "out", "--ray", "--mcap", tmp_path / "d.mcap", timeout=120)
    assert res.returncode == 2
    _one_error_line(res.stderr, "--mcap: not with --ray")
    res = _infer(None, "odometry", tmp_path / "a", tmp_path / "b", "--out", tmp_path / "out", timeout=120)
    assert res.returncode == 2
    _one_error_line(res.stderr, "2 sequences given: one at a time, or several at once on a Ray cluster with --ray")
    assert not (tmp_path / "out").exists()


@needs_ray
def test_a_run_into_a_folder_with_the_other_kinds_manifest_is_one_line_and_leaves_it(tmp_path: Path) -> None:
    from undemon.runtime.manifest import write_manifest

    out, seqs = tmp_path / "out", [tmp_path / "a", tmp_path / "b"]
    for seq in seqs:
        _street_crops(seq, 2, scale=0.5)
    for kind, command in (("depth", ("odometry", *seqs)), ("odometry", ("depth", SAMPLE))):
        write_manifest(out / "manifest.parquet", [{"input": "x", "outputs": [], "status": "done"}], kind)
        before = (out / "manifest.parquet").read_bytes()
        res = _infer(None, *command, "--out", out, "--ray", "127.0.0.1:9", timeout=120)
        assert res.returncode == 2
        other = "odometry" if kind == "depth" else "depth"
        _one_error_line(res.stderr, f"is the manifest of a {kind} run: give this {other} run another --out folder")
        assert (out / "manifest.parquet").read_bytes() == before and sorted(p.name for p in out.iterdir()) == [
            "manifest.parquet"]
