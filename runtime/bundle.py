"""Model bundles: a folder with ``disp.onnx`` (depth) and ``pose.onnx`` (ego-motion).

A bundle is what ``undemon-export`` writes (file names: ``undemon.model_format``). ``ModelBundle.load``
reads the folder's ``model.json`` first (``read_summary``: its values are validated), checks each
model file of the kinds a task needs (the fp32 and the int8 one) against the size and SHA-256 hash
recorded there (``verify_file``: a damaged file is refused before any backend reads it; ~1-2 ms per
MB, once per file and process), then opens the files the task runs on the chosen backend and
precision (``undemon.runtime.backends``), checks their metadata (kind, format version, input size,
the baseline ``model.json`` records) and keeps one session per file. A file ``model.json`` records
no hash for (older or hand-made models) still loads; ``describe()`` says it was not verified. With
no path it loads the bundled default model from the package ``undemon.models`` (folder
``models/default/``).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from undemon.errors import ModelError, first_line
from undemon.model_format import (
    INT8_FILES,
    IO_NAMES,
    KINDS,
    MODEL_FILES,
    SUMMARY_FILE,
    ModelMetadata,
    ModelSummary,
    file_sha256,
)
from undemon.precision import CHOICES
from undemon.runtime.backends import Choice, Session, choose, open_backend_session

__all__ = ["OnnxModel", "ModelBundle", "default_model_dir", "read_summary", "verify_file", "wrong_kind", "MODEL_FILES",
           "INT8_FILES", "PRECISIONS"]

#: "auto" = the fastest this CPU and installation allow (``undemon.runtime.backends.choose``)
PRECISIONS = CHOICES
_PURPOSE = {"disp": "depth", "pose": "ego-motion"}


def default_model_dir() -> Path:
    """Folder of the bundled default model (``undemon/models/default``); may not exist."""
    return Path(str(resources.files("undemon.models") / "default"))


@dataclass
class OnnxModel:
    """One ONNX file with its validated metadata and a session on one backend."""

    path: Path
    metadata: ModelMetadata
    session: Session = field(repr=False)
    input_name: str = ""
    output_names: tuple[str, ...] = ()

    @property
    def backend(self) -> str:
        """"onnxruntime" or "openvino"."""
        return self.session.backend

    @property
    def precision(self) -> str:
        """"fp32", "bf16" or "int8" (the arithmetic, not only the file)."""
        return self.session.precision

    @classmethod
    def open(cls, path: str | os.PathLike[str], threads: int | None = None, *, backend: str = "onnxruntime",
             precision: str | None = None) -> OnnxModel:
        """Open ``path`` on ``backend`` and validate its metadata against its graph.

        Args:
            precision: "fp32" / "bf16" / "int8"; None: the file's own ("int8" for an int8 file).

        Raises:
            ModelError: unreadable file, missing/invalid/newer metadata, graph that does not
                match the metadata (input name or shape, outputs).
        """
        p = Path(path)
        session = open_backend_session(p, backend, precision or _file_precision(p), threads)
        meta = ModelMetadata.from_props(session.metadata(), p)
        if precision is None and meta.precision == "int8" and session.precision != "int8":
            session.precision = "int8"
        in_name, out_name = IO_NAMES[meta.kind]
        names = getattr(session, "input_names", (session.input_name,))
        if len(names) != 1 or names[0] != in_name:
            raise ModelError(f"{p}: a {meta.kind} model must have one input named '{in_name}', found {list(names)}")
        channels = 3 if meta.kind == "disp" else 3 * meta.snippet
        expected = [1, channels, meta.input_height, meta.input_width]
        if list(session.input_shape) != expected:
            raise ModelError(f"{p}: input shape {list(session.input_shape)} does not match its metadata {expected}")
        outputs = tuple(session.output_names)
        if out_name not in outputs:
            raise ModelError(f"{p}: a {meta.kind} model must have an output named '{out_name}', found {list(outputs)}")
        return cls(p, meta, session, in_name, outputs)

    def run(self, x: np.ndarray, outputs: Iterable[str] | None = None) -> dict[str, np.ndarray]:
        """Run on ``x`` (float32, the graph's input shape); returns the named outputs."""
        names = list(outputs) if outputs is not None else list(self.output_names)
        return dict(zip(names, self.session.run(x, names)))

    @property
    def channels_last(self) -> bool:
        """Whether the session takes its input channels-last natively (``run_channels_last``)."""
        return bool(getattr(self.session, "channels_last", False))

    def run_channels_last(self, x: np.ndarray, outputs: Iterable[str] | None = None) -> dict[str, np.ndarray]:
        """``run`` on the input given as [1, H, W, C] (transposed to the graph's NCHW where the
        session does not take it so)."""
        names = list(outputs) if outputs is not None else list(self.output_names)
        return dict(zip(names, self.session.run_channels_last(x, names)))


def _bundle_location(path: str | os.PathLike[str] | None) -> Path:
    """The folder or file ``path`` names; None: the bundled default (ModelError when none is installed)."""
    if path is not None:
        return Path(path)
    folder = default_model_dir()
    if not (folder / MODEL_FILES["disp"]).is_file():
        raise ModelError(f"{folder}: no bundled default model is installed; export one with "
                         f"'undemon-export CHECKPOINT --out DIR' and pass --model DIR")
    return folder


def _open_kind(location: Path, kind: str, summary: ModelSummary | None, threads: int | None, precision: str,
               backend: str) -> tuple[OnnxModel, Choice, list[str]]:
    """(the ``kind`` network of the folder ``location`` at the chosen backend and precision, the
    choice, the names of its files ``model.json`` (``summary``, None: not read yet) records no hash for)."""
    fp32 = location / MODEL_FILES[kind]
    int8 = location / INT8_FILES[kind]
    has_int8 = int8.is_file()
    if not fp32.is_file() and not (has_int8 and precision in ("auto", "int8")):
        raise ModelError(f"{location}: no {fp32.name} in this model folder "
                         f"(the {_PURPOSE[kind]} model is needed here)")
    if precision == "int8" and not has_int8:
        raise ModelError(f"{location}: no {INT8_FILES[kind]} in this model folder (--precision int8 needs "
                         f"it: undemon-export --int8); use --precision auto or fp32")
    unverified = [f.name for f in (fp32, int8) if summary is not None and f.is_file() and not verify_file(summary, f)]
    choice = choose(backend, precision, has_int8_file=has_int8)
    file = int8 if choice.precision == "int8" else fp32
    model = OnnxModel.open(file, threads, backend=choice.backend, precision=choice.precision)
    if model.metadata.kind != kind:
        raise ModelError(wrong_kind(file, model.metadata.kind, kind))
    return model, choice, unverified


class ModelBundle:
    """The depth and/or pose model of one export; either may be absent."""

    def __init__(self, location: Path, disp: OnnxModel | None = None, pose: OnnxModel | None = None,
                 choices: dict[str, Choice] | None = None, unverified: Iterable[str] = ()) -> None:
        self.location = location
        self._models = {"disp": disp, "pose": pose}
        #: the backend / precision chosen per loaded kind, and why
        self.choices: dict[str, Choice] = dict(choices or {})
        #: names of the checked files ``model.json`` records no SHA-256 for (not verified)
        self.unverified: tuple[str, ...] = tuple(unverified)

    @classmethod
    def load(cls, path: str | os.PathLike[str] | None = None, *, need: Iterable[str] = ("disp", "pose"),
             threads: int | None = None, precision: str = "auto", backend: str = "auto") -> ModelBundle:
        """Open the models a task needs.

        Args:
            path: a bundle folder, a single ``.onnx`` file, or None for the bundled default.
            need: kinds to open, a subset of ("disp", "pose"); each must be present.
            threads: intra-op threads per session (default: all cores).
            precision: "auto" (per network: int8 when the folder has its int8 file, else bf16
                where the backend and CPU have it, else fp32), "fp32", "bf16" or "int8"
                (``undemon.runtime.backends``). A single file runs at its own precision
                (int8 file: int8; fp32 file: "auto" means bf16 / fp32 as above).
            backend: "auto" (OpenVINO when installed, else onnxruntime), "onnxruntime", "openvino".

        Raises:
            ModelError: a needed model is missing, unreadable, of the wrong kind or too new.
            BadInputError: a backend / precision this installation or model cannot run.
        """
        need = tuple(need)
        for kind in need:
            if kind not in KINDS:
                raise ValueError(f"unknown model kind {kind!r}")
        location = _bundle_location(path)
        if location.is_file():
            return cls._load_file(location, need, threads, precision, backend)
        if not location.exists():
            raise ModelError(f"{location}: model folder not found")
        # read first, so that a damaged file is refused before a backend reads it; a folder without
        # one is refused after its files opened (a file of the wrong kind says more)
        summary = read_summary(location) if (location / SUMMARY_FILE).is_file() else None
        models: dict[str, OnnxModel] = {}
        choices: dict[str, Choice] = {}
        unverified: list[str] = []
        for kind in need:
            models[kind], choices[kind], bad = _open_kind(location, kind, summary, threads, precision, backend)
            unverified += bad
        if summary is None:
            summary = read_summary(location)  # ModelError: no model.json
        for model in models.values():
            _check_baseline(summary, model)
        return cls(location, models.get("disp"), models.get("pose"), choices, unverified)

    @classmethod
    def _load_file(cls, file: Path, need: tuple[str, ...], threads: int | None, precision: str,
                   backend: str) -> ModelBundle:
        own = _file_precision(file)
        if own == "int8" and precision in ("fp32", "bf16"):
            raise ModelError(f"{file}: is an int8 file; --precision {precision} needs the fp32 file")
        if own != "int8" and precision == "int8":
            raise ModelError(f"{file}: is not an int8 file; --precision int8 needs one (undemon-export --int8)")
        choice = choose(backend, "int8" if own == "int8" else precision, has_int8_file=own == "int8")
        model = OnnxModel.open(file, threads, backend=choice.backend, precision=choice.precision)
        for kind in need:
            if model.metadata.kind != kind:
                raise ModelError(wrong_kind(file, model.metadata.kind, kind))
        return cls(file.parent, **{model.metadata.kind: model}, choices={model.metadata.kind: choice})

    def describe(self) -> str:
        """One line: the backend and precision of each loaded network, and why, e.g.
        ``backend: openvino, precision: int8 (depth: disp_int8.onnx) [auto: openvino installed; ...]``."""
        loaded = [(k, m) for k, m in self._models.items() if m is not None]
        reasons: list[str] = []
        for kind, _ in loaded:
            choice = self.choices.get(kind)
            for r in (choice.reason.split("; ") if choice else []):
                if r not in reasons:
                    reasons.append(r)
        if self.unverified:
            reasons.append(f"{', '.join(self.unverified)} not verified: {SUMMARY_FILE} records no sha256 for "
                           f"{'it' if len(self.unverified) == 1 else 'them'}")
        why = f" [{'; '.join(reasons)}]" if reasons else ""
        backends = sorted({m.backend for _, m in loaded})
        if len({m.precision for _, m in loaded}) == 1 and len(backends) == 1:
            files = ", ".join(f"{_PURPOSE[k]}: {m.path.name}" for k, m in loaded)
            return f"backend: {backends[0]}, precision: {loaded[0][1].precision} ({files}){why}"
        files = ", ".join(f"{_PURPOSE[k]} {m.backend} {m.precision} ({m.path.name})" for k, m in loaded)
        return f"backend: {files}{why}"

    def get(self, kind: str) -> OnnxModel:
        """The model of ``kind``; ModelError when this bundle was loaded without it."""
        model = self._models.get(kind)
        if model is None:
            raise ModelError(f"{self.location}: no {kind} model loaded (the {_PURPOSE[kind]} model is needed here)")
        return model

    def has(self, kind: str) -> bool:
        """Whether a model of ``kind`` is loaded."""
        return self._models.get(kind) is not None

    @property
    def disp(self) -> OnnxModel:
        """The disparity (depth) model."""
        return self.get("disp")

    @property
    def pose(self) -> OnnxModel:
        """The pose (ego-motion) model."""
        return self.get("pose")


def _file_precision(path: Path) -> str:
    """"int8" for an ``INT8_FILES`` name (or a name ending in ``_int8.onnx``), else "fp32"."""
    return "int8" if path.name in INT8_FILES.values() or path.name.endswith("_int8.onnx") else "fp32"


def wrong_kind(file: Path, actual: str, wanted: str) -> str:
    """The message for a model file of kind ``actual`` given where a ``wanted`` one is needed."""
    return (f"{file}: is the {_PURPOSE[actual]} model (kind={actual} in its metadata), not the {_PURPOSE[wanted]} "
            f"model; use {MODEL_FILES[wanted]} from the export folder")


def read_summary(folder: Path) -> ModelSummary:
    """The folder's ``model.json`` (``SUMMARY_FILE``, written by ``undemon-export``), validated
    (``ModelSummary.from_json``). ModelError naming the file when it is missing, unreadable, of
    another format or a newer version, or holds a value the runtime cannot use."""
    path = folder / SUMMARY_FILE
    if not path.is_file():
        raise ModelError(f"{folder}: no {SUMMARY_FILE} in this model folder (undemon-export writes it beside the "
                         f".onnx files); export the model again, or pass one .onnx file as --model")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ModelError(f"{path}: not a readable model summary ({first_line(exc)})") from None
    return ModelSummary.from_json(data, path)


def verify_file(summary: ModelSummary, file: Path) -> bool:
    """Check ``file`` against the size and SHA-256 ``summary`` records for it; False when it records
    no hash (an older or hand-made model: not verified).

    Raises:
        ModelError: the size differs (the folder mixes files of different exports) or the hash
            differs (the file is damaged or was replaced), naming the file.
    """
    entry = summary.entries.get(file.name)
    if entry is None:
        return False
    stat = file.stat()
    if entry.bytes is not None and entry.bytes != stat.st_size:
        raise ModelError(f"{summary.path}: lists {file.name} with {entry.bytes} bytes, but the file has "
                         f"{stat.st_size}: the folder mixes files of different exports")
    if entry.sha256 is None:
        return False
    actual = _sha256(str(file.resolve()), stat.st_size, stat.st_mtime_ns, stat.st_ino)
    if actual != entry.sha256:
        raise ModelError(f"{file}: damaged or replaced: its SHA-256 is {actual[:16]}..., {summary.path.name} "
                         f"records {entry.sha256[:16]}...; copy or export the model again")
    return True


@lru_cache(maxsize=64)
def _sha256(path: str, size: int, mtime_ns: int, inode: int) -> str:
    """``file_sha256`` once per file version and process (the server loads one model per worker)."""
    return file_sha256(path)


def _check_baseline(summary: ModelSummary, model: OnnxModel) -> None:
    """ModelError when ``model.json``'s baseline differs from the one in the file's metadata (the
    one depth is computed with)."""
    recorded = summary.baseline_m
    if recorded is not None and not math.isclose(recorded, model.metadata.baseline_m, rel_tol=1e-9):
        raise ModelError(f"{summary.path}: baseline_m is {recorded:g} m, but {model.path.name}'s metadata says "
                         f"{model.metadata.baseline_m:g} m: the folder mixes files of different exports")
