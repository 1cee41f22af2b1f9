"""The model-format contract (torch-free core): file names in a model folder and the ONNX metadata.

``undemon.export`` writes it and ``undemon.runtime`` reads it; neither owns it.

File names: a model folder (what ``undemon-export`` writes) holds ``MODEL_FILES`` (fp32) and
optionally ``INT8_FILES`` (int8 QDQ, ``undemon-export --int8``) and a ``model.json`` summary.

ONNX model metadata (``metadata_props``): the keys the exporter writes and the runtime checks.

Every undemon ONNX file carries string key/value pairs describing its input convention, the
training camera and rig, and its provenance. ``ModelMetadata.from_props`` validates them
(missing keys, unparseable numbers, a newer format version) and raises ``ModelError`` naming
the file.

The summary (``model.json``): ``ModelSummary.from_json`` validates what the runtime relies on (format,
version, baseline, the ``files`` / ``int8`` entries with their names, sizes and SHA-256 hashes).
"""

from __future__ import annotations

import hashlib
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from undemon.camera import Camera
from undemon.errors import ModelError
from undemon.precision import ARITHMETIC

__all__ = ["MODEL_FILES", "INT8_FILES", "SUMMARY_FILE", "FORMAT_VERSION", "INPUT_CONVENTION", "ROTATION_CONVENTION",
           "KINDS", "IO_NAMES", "NETWORK_STRIDE", "ModelMetadata", "ModelSummary", "SummaryEntry", "file_sha256"]

#: file name of each kind of model inside a model folder
MODEL_FILES = {"disp": "disp.onnx", "pose": "pose.onnx"}
#: the int8 version of each (``undemon-export --int8``), beside the fp32 file
INT8_FILES = {"disp": "disp_int8.onnx", "pose": "pose_int8.onnx"}
#: the export's JSON summary (network config, hashes, equivalence and int8 errors)
SUMMARY_FILE = "model.json"

FORMAT_VERSION = 1
INPUT_CONVENTION = "RGB float32 NCHW in [0,1]"
ROTATION_CONVENTION = "euler_xyz R=Rz*Ry*Rx radians; T_target->source"
KINDS = ("disp", "pose")
FLIP_ABOUT = ("centre", "principal-point")  # the training flip's axis (undemon.data.augment.FLIP_CENTRES)
#: graph input name and required output name per kind
IO_NAMES = {"disp": ("image", "disp"), "pose": ("snippet", "poses")}
#: the networks' total downsampling (7 stride-2 stages): input H and W are multiples of it, and
#: the coarsest feature map is H / NETWORK_STRIDE x W / NETWORK_STRIDE cells
NETWORK_STRIDE = 128

_REQUIRED = ("undemon_format_version", "kind", "input_height", "input_width", "input_convention", "snippet",
             "target_index", "rotation_convention", "baseline_m", "fx_px", "fy_px", "cx_px", "cy_px",
             "checkpoint_sha256", "precision", "undemon_version")


@dataclass(frozen=True)
class ModelMetadata:
    """Parsed metadata of one ONNX file; intrinsics in pixels at the network size."""

    kind: str
    format_version: int
    input_height: int
    input_width: int
    snippet: int
    target_index: int
    baseline_m: float
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    checkpoint_sha256: str
    precision: str
    undemon_version: str
    input_convention: str = INPUT_CONVENTION
    rotation_convention: str = ROTATION_CONVENTION
    #: where the training flip mirrored its snippets: "centre" (the paper; also every model written
    #: before the key existed) or "principal-point" (``undemon.data.augment.FLIP_CENTRES``)
    flip_about: str = "centre"

    @property
    def camera(self) -> Camera:
        """The training camera at the network input size."""
        return Camera(self.fx_px, self.fy_px, self.cx_px, self.cy_px, self.input_width, self.input_height,
                      source="model training camera")

    def to_props(self) -> dict[str, str]:
        """The ``metadata_props`` dictionary (all values strings)."""
        return {
            "undemon_format_version": str(self.format_version), "kind": self.kind,
            "input_height": str(self.input_height), "input_width": str(self.input_width),
            "input_convention": self.input_convention, "snippet": str(self.snippet),
            "target_index": str(self.target_index), "rotation_convention": self.rotation_convention,
            "baseline_m": repr(float(self.baseline_m)), "fx_px": repr(float(self.fx_px)),
            "fy_px": repr(float(self.fy_px)), "cx_px": repr(float(self.cx_px)), "cy_px": repr(float(self.cy_px)),
            "checkpoint_sha256": self.checkpoint_sha256, "precision": self.precision,
            "undemon_version": self.undemon_version, "flip_about": self.flip_about,
        }

    @classmethod
    def from_props(cls, props: Mapping[str, str], source: str | Path) -> ModelMetadata:
        """Parse and validate ``metadata_props`` read from the file ``source``.

        Raises:
            ModelError: not an undemon model, missing keys, bad numbers, unknown kind, newer format.
        """
        if "undemon_format_version" not in props:
            raise ModelError(f"{source}: not an undemon model (no 'undemon_format_version' in its metadata)")
        version = _number(props, "undemon_format_version", int, source)
        if version > FORMAT_VERSION:
            raise ModelError(f"{source}: model metadata has a newer format (version {version}; this undemon "
                             f"reads up to {FORMAT_VERSION}); upgrade undemon")
        if version < 1:
            raise ModelError(f"{source}: invalid model format version {version}")
        missing = [k for k in _REQUIRED if k not in props]
        if missing:
            raise ModelError(f"{source}: model metadata lacks {', '.join(missing)}")
        kind = props["kind"]
        if kind not in KINDS:
            raise ModelError(f"{source}: unknown model kind {kind!r} (expected one of {', '.join(KINDS)})")
        meta = cls(
            kind=kind, format_version=version,
            input_height=_number(props, "input_height", int, source),
            input_width=_number(props, "input_width", int, source),
            snippet=_number(props, "snippet", int, source),
            target_index=_number(props, "target_index", int, source),
            baseline_m=_number(props, "baseline_m", float, source),
            fx_px=_number(props, "fx_px", float, source), fy_px=_number(props, "fy_px", float, source),
            cx_px=_number(props, "cx_px", float, source), cy_px=_number(props, "cy_px", float, source),
            checkpoint_sha256=props["checkpoint_sha256"], precision=props["precision"],
            undemon_version=props["undemon_version"], input_convention=props["input_convention"],
            rotation_convention=props["rotation_convention"], flip_about=props.get("flip_about", "centre"),
        )
        if meta.flip_about not in FLIP_ABOUT:
            raise ModelError(f"{source}: unknown flip_about {meta.flip_about!r} in metadata "
                             f"(expected one of {', '.join(FLIP_ABOUT)})")
        if meta.input_height <= 0 or meta.input_width <= 0:
            raise ModelError(f"{source}: invalid input size {meta.input_height}x{meta.input_width} in metadata")
        if not all(math.isfinite(v) and v > 0 for v in (meta.baseline_m, meta.fx_px, meta.fy_px)):
            raise ModelError(f"{source}: metadata baseline_m and fx_px/fy_px must be positive finite numbers")
        if meta.snippet < 2 or not 0 <= meta.target_index < meta.snippet:
            raise ModelError(f"{source}: invalid snippet {meta.snippet} / target_index {meta.target_index}")
        return meta


def _number(props: Mapping[str, str], key: str, kind: type, source: str | Path):  # noqa: ANN202
    try:
        value = kind(props[key])
    except (KeyError, ValueError, TypeError):
        raise ModelError(f"{source}: metadata {key}={props.get(key)!r} is not a valid "
                         f"{'integer' if kind is int else 'number'}") from None
    if kind is float and value != value:  # NaN
        raise ModelError(f"{source}: metadata {key} is NaN")
    return value


def file_sha256(path: str | os.PathLike[str]) -> str:
    """Hex SHA-256 of a file (read in 1 MiB blocks; ~1-2 ms per MB)."""
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


_SHA256 = re.compile(r"[0-9a-f]{64}")


@dataclass(frozen=True)
class SummaryEntry:
    """One model file as ``model.json`` lists it: its name, size (bytes) and SHA-256 (None: not recorded)."""

    file: str
    bytes: int | None = None
    sha256: str | None = None


@dataclass(frozen=True)
class ModelSummary:
    """The parts of ``model.json`` the runtime relies on, validated.

    Attributes:
        path: the ``model.json`` file (for messages).
        baseline_m: the training rig's baseline (metres; None: not recorded).
        entries: file name -> ``SummaryEntry``, from the ``files`` (fp32) and ``int8`` sections.
    """

    path: Path
    baseline_m: float | None
    entries: Mapping[str, SummaryEntry]

    @classmethod
    def from_json(cls, data: object, path: str | os.PathLike[str]) -> ModelSummary:
        """Validate the parsed JSON of ``model.json`` at ``path``.

        Raises:
            ModelError: ``"<path>: <problem>"`` for another format, a newer or non-integer version, a
                baseline that is not a positive finite number, a step or a size that is not a whole
                number >= 0, an unknown precision, a malformed ``files`` / ``int8`` entry (another
                file name than the kind's, a hash that is not 64 hex digits).
        """
        p = Path(path)
        if not isinstance(data, dict) or data.get("format") != "undemon-model":
            raise ModelError(f"{p}: not an undemon model summary (\"format\": \"undemon-model\" expected)")
        version = data.get("format_version")
        if not _is_int(version):
            raise ModelError(f"{p}: format_version must be an integer, got {version!r}")
        if version > FORMAT_VERSION:
            raise ModelError(f"{p}: model format version {version} is newer than this undemon reads "
                             f"({FORMAT_VERSION}); upgrade undemon")
        baseline = data.get("baseline_m")
        if baseline is not None and not (_is_number(baseline) and math.isfinite(baseline) and baseline > 0):
            raise ModelError(f"{p}: baseline_m must be a positive finite number of metres, got {baseline!r}")
        step = data.get("step")
        if step is not None and not (_is_int(step) and step >= 0):
            raise ModelError(f"{p}: step must be a whole number >= 0, got {step!r}")
        precision = data.get("precision")
        if precision is not None and precision not in ARITHMETIC:
            raise ModelError(f"{p}: precision must be one of {', '.join(ARITHMETIC)}, got {precision!r}")
        entries: dict[str, SummaryEntry] = {}
        for section, names in (("files", MODEL_FILES), ("int8", INT8_FILES)):
            for entry in _section(data, section, names, p):
                entries[entry.file] = entry
        return cls(p, None if baseline is None else float(baseline), entries)


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _section(data: dict, section: str, names: Mapping[str, str], path: Path) -> list[SummaryEntry]:
    """The entries of ``data[section]`` (kind -> {"file", "bytes", "sha256", ...}); ModelError naming ``path``."""
    entries = data.get(section) or {}
    if not isinstance(entries, dict):
        raise ModelError(f"{path}: \"{section}\" must be an object")
    out = []
    for kind, entry in entries.items():
        where = f"{path}: {section}.{kind}"
        if kind not in names:
            raise ModelError(f"{where}: unknown model kind (expected one of {', '.join(names)})")
        if not isinstance(entry, dict):
            raise ModelError(f"{where} must be an object")
        file, size, sha = entry.get("file", names[kind]), entry.get("bytes"), entry.get("sha256")
        if file != names[kind]:
            raise ModelError(f"{where}.file must be {names[kind]!r}, got {file!r}")
        if size is not None and not (_is_int(size) and size >= 0):
            raise ModelError(f"{where}.bytes must be a whole number >= 0, got {size!r}")
        if sha is not None and not (isinstance(sha, str) and _SHA256.fullmatch(sha)):
            raise ModelError(f"{where}.sha256 must be 64 lower-case hex digits, got {str(sha)[:80]!r}")
        out.append(SummaryEntry(file, size, sha))
    return out
