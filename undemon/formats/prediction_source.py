"""Which image each of ``undemon-infer depth``'s outputs was predicted from (torch-free).

KITTI names the frames of every drive alike (``0000000000.png``), so a folder of
``STEM_depth.npy`` files cannot tell by its names which drive it holds. ``undemon-infer depth``
writes beside each image's outputs a record, ``OUT/.undemon-sources/STEM.json``: ``{"image": the
input's resolved path, "sha256": the input file's SHA-256}`` (``sha256`` null for a video's frame),
atomically, after the outputs (an interrupted write leaves outputs without a record, never a record
of other outputs). ``undemon-eval depth --pred OUT`` compares each record with the split image it
scores (by content: a data set that moved still matches) and refuses a prediction of another
image; outputs written before the record existed have none and are matched by name, with a note.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from undemon.atomic import atomic_write_text
from undemon.errors import BadInputError
from undemon.model_format import file_sha256  # the one file hash of the package
from undemon.wording import counted

__all__ = ["INFER_DEPTH_SUFFIX", "SOURCES_DIR", "record_path", "forget_source", "write_source", "read_source",
           "check_source", "missing_records_note"]

#: the name ``undemon-infer depth`` gives an image's depth (``STEM_depth.npy``, metres), which
#: ``undemon-eval depth --pred`` reads
INFER_DEPTH_SUFFIX = "_depth.npy"

#: the folder of the records, inside the output folder (hidden: it is no output of its own)
SOURCES_DIR = ".undemon-sources"


def record_path(folder: Path, stem: str) -> Path:
    """The record of the outputs ``STEM_*`` in ``folder``."""
    return Path(folder) / SOURCES_DIR / f"{stem}.json"


def forget_source(folder: Path, stem: str) -> None:
    """Remove the record of ``stem`` before its outputs are rewritten (a stale record of another image
    must not vouch for them if the run stops before the new one is written)."""
    record_path(folder, stem).unlink(missing_ok=True)


def write_source(folder: Path, stem: str, image: Path, video_frame: bool = False) -> None:
    """Record that the outputs ``STEM_*`` in ``folder`` were predicted from ``image`` (a frame of the
    video ``image`` when ``video_frame``), atomically."""
    record = {"image": str(Path(image).resolve()), "sha256": None if video_frame else file_sha256(image)}
    atomic_write_text(record_path(folder, stem), json.dumps(record) + "\n")


def read_source(folder: Path, stem: str) -> dict | None:
    """The record of ``stem`` in ``folder``; None without one (outputs of an older undemon-infer).

    Raises BadInputError naming the record when it cannot be read.
    """
    path = record_path(folder, stem)
    if not path.is_file():
        return None
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise BadInputError(f"{path}: unreadable record of the predicted image ({type(exc).__name__})") from None
    if not isinstance(record, dict) or not isinstance(record.get("image"), str):
        raise BadInputError(f"{path}: not a record of the predicted image (no 'image' path)")
    return record


def check_source(prediction: Path, record: dict, image: Path) -> None:
    """Refuse (BadInputError naming ``prediction``) a prediction whose ``record`` names another image
    than the split's ``image``: other bytes, or a video's frame."""
    if record.get("sha256") is None:
        raise BadInputError(f"{prediction}: predicted from a frame of the video {record['image']}, not from the "
                            f"split's image {image}")
    if record["sha256"] == file_sha256(image):
        return
    if Path(record["image"]) == Path(image).resolve():
        raise BadInputError(f"{prediction}: predicted from {image} before its bytes changed; predict it again")
    raise BadInputError(f"{prediction}: predicted from {record['image']}, not from the split's image {image} "
                        "(same name, another image)")


def missing_records_note(folder: Path, stems: Sequence[str]) -> str | None:
    """The note for split images whose outputs in ``folder`` have no record (matched by name only),
    or None when every one has."""
    missing = sum(1 for s in stems if not record_path(folder, s).is_file())
    if not missing:
        return None
    return (f"note: {folder}: {missing} of {counted(len(stems), 'prediction')} carry no record of the image "
            "they were predicted from (written by an older undemon-infer depth): matched by file name only")
