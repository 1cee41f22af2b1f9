"""The manifest of a cluster run, ``OUT/manifest.parquet``, and which inputs an earlier run completed.

One row per input of ``undemon-infer depth --ray``, in input order (Parquet, through pyarrow,
which the ``cluster`` extra installs with Ray Data), written atomically when the run ends; and one
row per sequence of ``undemon-infer odometry --ray``, rewritten (atomically) as each sequence ends:

    input         the input file (depth) or sequence (odometry) as given (str)
    outputs       the names of its files in OUT (list of str; a video: every frame's; a sequence:
                  every file of its folder, as NAME/FILE)
    status        "done", "failed" (a bad input: ``error`` says why) or "skipped" (``--resume``:
                  complete from an earlier run)
    error         the one-line problem of a failed input, else null
    milliseconds  its wall time in its worker's pipeline (float64; 0 when skipped or failed)
    frames        frames written (int64)
    backend       the depth network's backend ("onnxruntime", "openvino"; null when skipped, and
                  for a sequence)
    precision     its arithmetic ("fp32", "bf16", "int8"; null as backend)

The file's Parquet metadata names the kind of run that wrote it (``RUN_KINDS``), so that a run of
the other kind into the same folder is refused (``check_manifest_kind``) instead of replacing it.

``completed_outputs`` is depth ``--resume``'s test: an input is complete when every ``--save``
file of it is in OUT and its record (``OUT/.undemon-sources/STEM.json``, written after its files:
``undemon.formats.prediction_source``) names that input. ``completed_rows`` is odometry's: a
sequence is complete when an earlier manifest lists it as done and every file it lists is there.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from undemon.atomic import atomic_path
from undemon.errors import BadInputError
from undemon.formats.prediction_source import read_source
from undemon.runtime.sources import InputItem, VideoReader
from undemon.runtime.writers import output_names

__all__ = ["MANIFEST_NAME", "COLUMNS", "RUN_KINDS", "write_manifest", "read_manifest", "manifest_kind",
           "check_manifest_kind", "completed_outputs", "completed_rows"]

#: the manifest's file name in the output folder
MANIFEST_NAME = "manifest.parquet"
#: its columns, in order
COLUMNS = ("input", "outputs", "status", "error", "milliseconds", "frames", "backend", "precision")
#: the runs that write a manifest: images' depth (``undemon-infer depth --ray``) and sequences' odometry
RUN_KINDS = ("depth", "odometry")
#: the Parquet metadata key that holds the kind
_KIND_KEY = b"undemon.run"


def _schema(kind: str) -> Any:
    import pyarrow as pa

    return pa.schema([("input", pa.string()), ("outputs", pa.list_(pa.string())), ("status", pa.string()),
                      ("error", pa.string()), ("milliseconds", pa.float64()), ("frames", pa.int64()),
                      ("backend", pa.string()), ("precision", pa.string())], metadata={_KIND_KEY: kind.encode()})


def write_manifest(path: Path, rows: Sequence[dict[str, Any]], kind: str) -> None:
    """Write ``rows`` (dicts with at least ``COLUMNS``) of a ``kind`` run to ``path`` as Parquet, atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist([{c: row.get(c) for c in COLUMNS} for row in rows], schema=_schema(kind))
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def read_manifest(path: Path) -> list[dict[str, Any]]:
    """The rows of a manifest (BadInputError naming it when it is not one)."""
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:
        raise BadInputError(f"{path}: not a readable manifest ({type(exc).__name__})") from None
    return table.to_pylist()


def manifest_kind(path: Path) -> str | None:
    """The kind of run (``RUN_KINDS``) that wrote the manifest ``path``; None when there is none.

    A manifest without the metadata is read by its rows: a depth run records each image's backend,
    an odometry run never does."""
    import pyarrow.parquet as pq

    if not path.is_file():
        return None
    try:
        kind = (pq.read_schema(path).metadata or {}).get(_KIND_KEY)
    except (OSError, ValueError) as exc:
        raise BadInputError(f"{path}: not a readable manifest ({type(exc).__name__})") from None
    if kind is not None:
        return kind.decode()
    return "depth" if any(row.get("backend") for row in read_manifest(path)) else "odometry"


def check_manifest_kind(out_dir: Path, kind: str) -> None:
    """BadInputError when ``out_dir`` holds the manifest of a run of another kind than ``kind``:
    writing there would replace it, and with it the other run's ``--resume``."""
    path = out_dir / MANIFEST_NAME
    found = manifest_kind(path)
    if found is not None and found != kind:
        raise BadInputError(f"{path} is the manifest of a {found} run: give this {kind} run another --out folder")


def completed_rows(path: Path) -> dict[str, dict[str, Any]]:
    """The rows of the manifest ``path`` (absent: none) whose input was done (or skipped, complete
    before) and whose every output is a file in the manifest's folder, by the input's resolved path."""
    if not path.is_file():
        return {}
    root = path.parent
    return {str(Path(row["input"]).resolve()): row for row in read_manifest(path)
            if row.get("status") in ("done", "skipped") and row.get("outputs")
            and all((root / name).is_file() for name in row["outputs"])}


def _frame_stems(item: InputItem) -> list[str] | None:
    """The output stems of ``item``: its stem, or a video's frames by its container's count (None:
    an unreadable video, never complete)."""
    if not item.is_video:
        return [item.path.stem]
    try:
        count = VideoReader(item.path).frame_count
    except BadInputError:
        return None
    return [f"{item.path.stem}_{i:06d}" for i in range(count)] if count > 0 else None


def completed_outputs(item: InputItem, out_dir: Path, save: Sequence[str]) -> list[str] | None:
    """The names of ``item``'s files in ``out_dir`` when an earlier run wrote all of them (every
    ``save`` kind of every frame, and a record naming ``item`` for each), else None. A video
    counts as complete when every frame its container lists has them."""
    stems = _frame_stems(item)
    if stems is None:
        return None
    image = str(item.path.resolve())
    names: list[str] = []
    for stem in stems:
        files = output_names(stem, save)
        if not all((out_dir / f).is_file() for f in files):
            return None
        try:
            record = read_source(out_dir, stem)
        except BadInputError:
            return None
        if record is None or record.get("image") != image:
            return None
        names += files
    return names
