"""Model bundles: a folder with ``disp.onnx`` (depth) and ``pose.onnx`` (ego-motion).

A bundle is what ``undemon-export`` writes (plus a ``model.json`` summary). ``ModelBundle.load``
opens the ONNX files a task needs, checks their metadata (kind, format version, input size) and
keeps one onnxruntime session per file. With no path it loads the bundled default model from the
package ``undemon.models`` (folder ``models/default/``).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np
import onnxruntime as ort

from undemon.camera import Camera
from undemon.errors import ModelError
from undemon.runtime.metadata import IO_NAMES, KINDS, ModelMetadata
from undemon.runtime.session import open_session

__all__ = ["OnnxModel", "ModelBundle", "default_model_dir", "model_file", "MODEL_FILES", "INT8_FILES", "PRECISIONS"]

#: file name of each kind of model inside a bundle folder
MODEL_FILES = {"disp": "disp.onnx", "pose": "pose.onnx"}
#: the int8 version of each (``undemon-export --int8``), beside the fp32 file
INT8_FILES = {"disp": "disp_int8.onnx", "pose": "pose_int8.onnx"}
#: "auto" = int8 when the folder has it, else fp32
PRECISIONS = ("auto", "fp32", "int8")
_PURPOSE = {"disp": "depth", "pose": "ego-motion"}


def default_model_dir() -> Path:
    """Folder of the bundled default model (``undemon/models/default``); may not exist."""
    return Path(str(resources.files("undemon.models") / "default"))


def model_file(folder: Path, kind: str, precision: str = "auto") -> Path:
    """The ``kind`` model file of a bundle folder: ``INT8_FILES`` when ``precision`` is "int8",
    or "auto" and that file exists; else ``MODEL_FILES``."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    int8 = folder / INT8_FILES[kind]
    return int8 if precision == "int8" or (precision == "auto" and int8.is_file()) else folder / MODEL_FILES[kind]


@dataclass
class OnnxModel:
    """One ONNX file with its validated metadata and an onnxruntime session."""

    path: Path
    metadata: ModelMetadata
    session: ort.InferenceSession = field(repr=False)
    input_name: str = ""
    output_names: tuple[str, ...] = ()

    @classmethod
    def open(cls, path: str | os.PathLike[str], threads: int | None = None) -> "OnnxModel":
        """Open ``path`` and validate its metadata against its graph.

        Raises:
            ModelError: unreadable file, missing/invalid/newer metadata, graph that does not
                match the metadata (input name or shape, outputs).
        """
        p = Path(path)
        session = open_session(p, threads)
        meta = ModelMetadata.from_props(session.get_modelmeta().custom_metadata_map, p)
        in_name, out_name = IO_NAMES[meta.kind]
        inputs = session.get_inputs()
        if len(inputs) != 1 or inputs[0].name != in_name:
            raise ModelError(f"{p}: a {meta.kind} model must have one input named '{in_name}', "
                             f"found {[i.name for i in inputs]}")
        channels = 3 if meta.kind == "disp" else 3 * meta.snippet
        expected = [1, channels, meta.input_height, meta.input_width]
        if list(inputs[0].shape) != expected:
            raise ModelError(f"{p}: input shape {inputs[0].shape} does not match its metadata {expected}")
        outputs = tuple(o.name for o in session.get_outputs())
        if out_name not in outputs:
            raise ModelError(f"{p}: a {meta.kind} model must have an output named '{out_name}', found {list(outputs)}")
        return cls(p, meta, session, in_name, outputs)

    def run(self, x: np.ndarray, outputs: Iterable[str] | None = None) -> dict[str, np.ndarray]:
        """Run on ``x`` (float32, the graph's input shape); returns the named outputs."""
        names = list(outputs) if outputs is not None else list(self.output_names)
        values = self.session.run(names, {self.input_name: np.ascontiguousarray(x, dtype=np.float32)})
        return dict(zip(names, values))


class ModelBundle:
    """The depth and/or pose model of one export; either may be absent."""

    def __init__(self, location: Path, disp: OnnxModel | None = None, pose: OnnxModel | None = None) -> None:
        self.location = location
        self._models = {"disp": disp, "pose": pose}

    @classmethod
    def load(cls, path: str | os.PathLike[str] | None = None, *, need: Iterable[str] = ("disp", "pose"),
             threads: int | None = None, precision: str = "auto") -> "ModelBundle":
        """Open the models a task needs.

        Args:
            path: a bundle folder, a single ``.onnx`` file, or None for the bundled default.
            need: kinds to open, a subset of ("disp", "pose"); each must be present.
            threads: intra-op threads per session (default: all cores).
            precision: in a folder, "auto" opens ``disp_int8.onnx`` / ``pose_int8.onnx`` when
                present and the fp32 file otherwise; "fp32" / "int8" ask for one.

        Raises:
            ModelError: a needed model is missing, unreadable, of the wrong kind or too new.
        """
        need = tuple(need)
        for kind in need:
            if kind not in KINDS:
                raise ValueError(f"unknown model kind {kind!r}")
        if path is None:
            folder = default_model_dir()
            if not (folder / MODEL_FILES["disp"]).is_file():
                raise ModelError(f"{folder}: no bundled default model is installed; export one with "
                                 f"'undemon-export CHECKPOINT --out DIR' and pass --model DIR")
            location = folder
        else:
            location = Path(path)
        if location.is_file():
            return cls._load_file(location, need, threads)
        if not location.exists():
            raise ModelError(f"{location}: model folder not found")
        models: dict[str, OnnxModel] = {}
        for kind in need:
            file = model_file(location, kind, precision)
            if not file.is_file():
                raise ModelError(f"{location}: no {file.name} in this model folder "
                                 f"(the {_PURPOSE[kind]} model is needed here)")
            model = OnnxModel.open(file, threads)
            if model.metadata.kind != kind:
                raise ModelError(_wrong_kind(file, model.metadata.kind, kind))
            models[kind] = model
        return cls(location, models.get("disp"), models.get("pose"))

    @classmethod
    def _load_file(cls, file: Path, need: tuple[str, ...], threads: int | None) -> "ModelBundle":
        model = OnnxModel.open(file, threads)
        for kind in need:
            if model.metadata.kind != kind:
                raise ModelError(_wrong_kind(file, model.metadata.kind, kind))
        return cls(file.parent, **{model.metadata.kind: model})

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

    def training_camera(self) -> Camera:
        """The training camera at the depth (else pose) network's input size."""
        model = self._models["disp"] or self._models["pose"]
        if model is None:
            raise ModelError(f"{self.location}: no model loaded")
        return model.metadata.camera


def _wrong_kind(file: Path, actual: str, wanted: str) -> str:
    names = {"disp": "depth", "pose": "pose"}
    return (f"{file}: is a {names[actual]} model (kind={actual} in its metadata), not a {names[wanted]} model; "
            f"use {MODEL_FILES[wanted]} from the export folder")
