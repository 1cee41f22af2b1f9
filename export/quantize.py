"""fp32 ONNX -> int8 ONNX: static QDQ quantisation calibrated on real frames (onnxruntime).

Recipe (each step measured on the paper-size network, see ``benchmarks/README.md``):

* onnxruntime's ``quant_pre_process`` (shape inference + basic graph optimisation);
* the exact lean-graph rewrites of ``export.lean_graph``: the upsampled disparity zero-padded
  so the decoder convs reading it get 20 / 68 / 132 input channels (multiples of 4: ~2x faster
  int8 kernels than 18 / 66 / 130); the output head pruned to the one channel used and decomposed;
* static QDQ quantisation (``quantize_static``): activations uint8 (asymmetric), weights int8
  per output channel, MinMax calibration on real frames (``export.calibration``);
* kept in float: every ``sigmoid`` with what follows it (``DISP_MAX * s`` clamped at ``DISP_MIN``),
  the bilinear disparity upsampling and the output head's conv (uint8 steps of 0.3 / 255 would
  be ~10% of a far pixel's disparity; "split" also keeps the disparity convs float). The
  coarse heads' convs are int8: their logits only feed the next decoder stage.

An int8 file keeps the fp32 file's metadata with ``precision`` = ``int8`` (plus
``quantization`` and ``calibration`` descriptions), passes ``onnx.checker`` and is compared with
the fp32 model on held-out inputs before it is written (atomically) as ``<kind>_int8.onnx``.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort

from undemon.atomic import atomic_write_bytes, atomic_write_text
from undemon.disparity import depth_from_disparity_fraction
from undemon.errors import ModelError, first_line
from undemon.export.calibration import calibration_set
from undemon.export.lean_graph import (
    decompose_single_output_convs,
    pad_disparity_concats,
    prune_sliced_head,
    split_disparity_convs,
)
from undemon.export.onnx_io import check_onnx, set_metadata
from undemon.model_format import INT8_FILES, MODEL_FILES, SUMMARY_FILE, ModelMetadata
from undemon.runtime.session import session_options

__all__ = ["QuantizeOptions", "ErrorStats", "QuantizeResult", "float_head_nodes", "quantize_model",
           "compare_outputs", "depth_differences", "quantize_export", "MAX_DEPTH_M", "DEFAULT_CALIB_FRAMES",
           "DEFAULT_HELD_OUT"]

#: depth cap of the error statistics (the evaluation's 80 m)
MAX_DEPTH_M = 80.0
DEFAULT_CALIB_FRAMES = 16
DEFAULT_HELD_OUT = 4
MODEL_JSON = SUMMARY_FILE


@dataclass(frozen=True)
class QuantizeOptions:
    """Quantisation settings (defaults = the measured recipe of the module docstring).

    Attributes:
        activations, weights: "u8" or "s8" (U8S8 runs 1.5-2x faster than S8S8 on this CPU).
        per_channel: per-output-channel weight scales.
        method: calibration "minmax", "percentile" (99.999%) or "entropy".
        float_heads: keep sigmoid, what follows it, the bilinear upsampling and the output
            head's conv in float (the coarse heads' convs are int8).
        lean_graph: apply the exact rewrites of ``export.lean_graph`` first.
        disparity: how the upsampled disparity enters its decoder conv (with ``lean_graph``):
            "pad" (zero channels up to a multiple of 4, ``pad_disparity_concats``), "split" (its
            own float conv, ``split_disparity_convs``) or "none" (as exported).
    """

    activations: str = "u8"
    weights: str = "s8"
    per_channel: bool = True
    method: str = "minmax"
    float_heads: bool = True
    lean_graph: bool = True
    disparity: str = "pad"

    def describe(self) -> str:
        """One line for the metadata and the logs."""
        scope = "per-channel" if self.per_channel else "per-tensor"
        parts = [f"QDQ static, activations {self.activations}, weights {self.weights} {scope}",
                 f"{self.method} calibration"]
        if self.float_heads:
            parts.append("disparity heads float")
        if self.lean_graph:
            parts.append(f"lean graph (disparity: {self.disparity})")
        return ", ".join(parts)


@dataclass(frozen=True)
class ErrorStats:
    """int8 vs fp32 on held-out inputs.

    depth (kind "disp"), as the depth evaluation would see it: metric depth Z = f_x b / (d W)
    from the model's metadata, pixels where the fp32 depth is within ``MAX_DEPTH_M`` (the
    evaluation cap), int8 depth clipped to [1e-3, MAX_DEPTH_M]; ``rel_*`` = |Z_int8 - Z_fp32| /
    Z_fp32 over those pixels; ``abs_max`` = max |d_int8 - d_fp32| (fraction of width, all
    pixels). pose: ``rel_*`` = |t_int8 - t_fp32| / |t_fp32| per source frame; ``abs_max`` = max
    rotation difference (radians).
    """

    kind: str
    inputs: int
    rel_mean: float
    rel_p99: float
    rel_max: float
    abs_max: float

    def describe(self) -> str:
        """One line."""
        what, unit = ("depth (<= 80 m)", "of width") if self.kind == "disp" else ("translation", "rad rotation")
        return (f"int8 vs fp32 on {self.inputs} held-out inputs: {what} rel. diff mean {self.rel_mean:.4f}, "
                f"p99 {self.rel_p99:.4f}, max {self.rel_max:.4f}; max abs {self.abs_max:.2e} {unit}")

    def as_dict(self) -> dict[str, object]:
        """JSON-ready fields."""
        return {"kind": self.kind, "inputs": self.inputs, "rel_mean": self.rel_mean, "rel_p99": self.rel_p99,
                "rel_max": self.rel_max, "abs_max": self.abs_max}


@dataclass
class QuantizeResult:
    """What ``quantize_model`` wrote and measured."""

    path: Path
    metadata: ModelMetadata
    errors: ErrorStats
    float_nodes: list[str] = field(default_factory=list)
    seconds: float = 0.0


_TYPES = {"u8": "QUInt8", "s8": "QInt8"}
#: elementwise ops that follow a head's sigmoid (scale, offset, clamp, channel slice)
_HEAD_TAIL_OPS = ("Mul", "Add", "Sub", "Div", "Clip", "Max", "Min", "Slice", "Identity")
_METHODS = {"minmax": "MinMax", "percentile": "Percentile", "entropy": "Entropy"}


def _is_linear_resize(node: onnx.NodeProto) -> bool:
    mode = next((a.s for a in node.attribute if a.name == "mode"), b"nearest")
    return node.op_type == "Resize" and mode in (b"linear", b"cubic")


def float_head_nodes(model: onnx.ModelProto) -> list[str]:
    """Names of the disparity-head nodes to keep in float.

    Per ``Sigmoid``: the sigmoid, the elementwise ops after it (scale, offset, clamp, channel
    slice) and the bilinear ``Resize`` nodes upsampling the result; also the conv producing the sigmoid's
    input when the head feeds a graph output (the finest head).
    """
    producers = {o: n for n in model.graph.node for o in n.output}
    consumers: dict[str, list[onnx.NodeProto]] = {}
    for node in model.graph.node:
        for name in node.input:
            consumers.setdefault(name, []).append(node)
    outputs = {o.name for o in model.graph.output}
    names: list[str] = []
    for node in model.graph.node:
        if node.op_type != "Sigmoid":
            continue
        head, frontier, reaches_output = [], [node], False
        while frontier:
            current = frontier.pop()
            head.append(current.name)
            reaches_output = reaches_output or any(o in outputs for o in current.output)
            for out in current.output:
                frontier += [n for n in consumers.get(out, [])
                             if n.op_type in _HEAD_TAIL_OPS or _is_linear_resize(n)]
        conv = producers.get(node.input[0])
        if reaches_output and conv is not None and conv.op_type == "Conv":
            head.append(conv.name)
        names += head
    if any(not n for n in names):
        raise ModelError("graph has unnamed nodes in its disparity heads; cannot keep them in float")
    return list(dict.fromkeys(names))


class _Reader:
    """onnxruntime ``CalibrationDataReader`` over a list of inputs."""

    def __init__(self, name: str, inputs: Sequence[np.ndarray]) -> None:
        self._items = iter([{name: np.ascontiguousarray(x, np.float32)} for x in inputs])

    def get_next(self) -> dict[str, np.ndarray] | None:
        return next(self._items, None)


def _input_name(model: onnx.ModelProto) -> str:
    inits = {t.name for t in model.graph.initializer}
    names = [i.name for i in model.graph.input if i.name not in inits]
    if len(names) != 1:
        raise ModelError(f"expected one graph input, found {names}")
    return names[0]


def _run_all(model: bytes | str, inputs: Iterable[np.ndarray]) -> list[np.ndarray]:
    session = ort.InferenceSession(model, session_options(), providers=["CPUExecutionProvider"])
    in_name, out_name = session.get_inputs()[0].name, session.get_outputs()[0].name
    return [session.run([out_name], {in_name: np.ascontiguousarray(x, np.float32)})[0] for x in inputs]


def _check_same_function(original: str, rewritten: str, inputs: Sequence[np.ndarray]) -> None:
    """The rewritten fp32 graph must compute what the original does (rtol 1e-4, atol 1e-6)."""
    for a, b in zip(_run_all(original, inputs), _run_all(rewritten, inputs)):
        if a.shape != b.shape or not np.allclose(a, b, rtol=1e-4, atol=1e-6):
            diff = float(np.abs(a - b).max()) if a.shape == b.shape else float("nan")
            raise ModelError(f"{original}: the lean-graph rewrite changed the float outputs (max |diff| "
                             f"{diff:.3g}); this is a bug in undemon.export.lean_graph")


def depth_differences(fp32: np.ndarray, int8: np.ndarray, meta: ModelMetadata) -> np.ndarray:
    """|Z_int8 - Z_fp32| / Z_fp32 over the pixels whose fp32 depth is within ``MAX_DEPTH_M``
    (disparities as fractions of width; see ``ErrorStats``)."""
    ref = depth_from_disparity_fraction(fp32, meta.fx_px, meta.baseline_m, meta.input_width).astype(np.float64)
    got = depth_from_disparity_fraction(int8, meta.fx_px, meta.baseline_m, meta.input_width).astype(np.float64)
    got = np.clip(np.nan_to_num(got, nan=MAX_DEPTH_M), 1e-3, MAX_DEPTH_M)  # no disparity: as far as counted
    keep = ref <= MAX_DEPTH_M  # NaN (no fp32 disparity) is never <= the cap
    return np.abs(got[keep] - ref[keep]) / ref[keep]


def compare_outputs(meta: ModelMetadata, fp32: Sequence[np.ndarray], int8: Sequence[np.ndarray]) -> ErrorStats:
    """``ErrorStats`` of int8 outputs against fp32 outputs of the same inputs (same order).

    Raises:
        ModelError: the int8 outputs are not finite.
    """
    got_all = np.concatenate([a.ravel() for a in int8])
    if not np.isfinite(got_all).all():
        raise ModelError(f"the int8 {meta.kind} model returns non-finite values")
    if meta.kind == "disp":
        ref = np.concatenate([a.ravel() for a in fp32])
        rel = depth_differences(ref, got_all, meta)
        if rel.size == 0:  # every pixel beyond the cap: compare the disparities instead
            rel = np.abs(got_all.astype(np.float64) - ref) / np.maximum(np.abs(ref), 1e-12)
        abs_max = float(np.abs(got_all.astype(np.float64) - ref).max())
    else:
        ref = np.concatenate([a.reshape(-1, 6) for a in fp32]).astype(np.float64)
        got = got_all.reshape(-1, 6).astype(np.float64)
        norm = np.maximum(np.linalg.norm(ref[:, :3], axis=1), 1e-12)
        rel = np.linalg.norm(got[:, :3] - ref[:, :3], axis=1) / norm
        abs_max = float(np.abs(got[:, 3:] - ref[:, 3:]).max())
    return ErrorStats(meta.kind, len(fp32), float(rel.mean()), float(np.percentile(rel, 99)), float(rel.max()), abs_max)


def _prepare(model: onnx.ModelProto, path: Path, options: QuantizeOptions) -> tuple[onnx.ModelProto, list[str], bool]:
    """(pre-processed and rewritten graph, nodes to keep in float, whether it was rewritten)."""
    from onnxruntime.quantization.shape_inference import quant_pre_process

    quant_pre_process(model, str(path), skip_symbolic_shape=True)
    prepared = onnx.load(str(path))
    float_nodes = float_head_nodes(prepared) if options.float_heads else []
    changed = False
    if options.lean_graph:
        if options.disparity not in ("pad", "split", "none"):
            raise ValueError(f"disparity must be 'pad', 'split' or 'none', got {options.disparity!r}")
        disp_convs = split_disparity_convs(prepared) if options.disparity == "split" else []
        if options.disparity == "pad":
            float_nodes += pad_disparity_concats(prepared)  # padding the float disparity: no uint8 Pad
        prune_sliced_head(prepared)
        taps = decompose_single_output_convs(prepared)
        float_nodes += disp_convs + taps
        changed = True
    return prepared, float_nodes, changed


def _int8_file(qmodel: onnx.ModelProto, model: onnx.ModelProto, meta: ModelMetadata, options: QuantizeOptions,
               calibration_note: str, name: str) -> tuple[ModelMetadata, bytes]:
    """(int8 metadata, serialised file) of the quantised graph ``qmodel`` of the fp32 ``model``: its
    properties with precision int8, the recipe and the calibration note; past the checker (as ``name``)."""
    int8_meta = ModelMetadata(**{**meta.__dict__, "precision": "int8"})
    props = {**{p.key: p.value for p in model.metadata_props}, **int8_meta.to_props(),
             "quantization": options.describe()}
    if calibration_note:
        props["calibration"] = calibration_note
    set_metadata(qmodel, props, doc=f"{model.doc_string} (int8: {options.describe()})".strip())
    qmodel.producer_name = "undemon-export"
    check_onnx(qmodel, name)
    return int8_meta, qmodel.SerializeToString()


def quantize_model(fp32_path: str | os.PathLike[str], out_path: str | os.PathLike[str],
                   calib: Sequence[np.ndarray], held_out: Sequence[np.ndarray], *,
                   options: QuantizeOptions = QuantizeOptions(), calibration_note: str = "",
                   log: Callable[[str], None] = lambda _m: None) -> QuantizeResult:
    """Quantise one undemon ONNX file (``disp.onnx`` or ``pose.onnx``) to int8.

    Args:
        fp32_path: the fp32 model written by the exporter.
        out_path: the int8 file to write (atomically).
        calib: calibration inputs, float32 [1, C, H, W] each (``export.calibration``).
        held_out: other inputs for the int8 vs fp32 comparison (not used for calibration).
        calibration_note: where the frames came from (stored in the metadata).

    Raises:
        ModelError: not an undemon model, no calibration inputs, quantisation failed, or the
            int8 graph fails the checker or returns non-finite values.
    """
    from onnxruntime.quantization import CalibrationMethod, QuantFormat, QuantType, quantize_static

    t0 = time.perf_counter()
    src, dst = Path(fp32_path), Path(out_path)
    try:
        model = onnx.load(str(src))
    except Exception as exc:  # noqa: BLE001 - DecodeError, OSError, ...
        raise ModelError(f"{src}: not a readable ONNX model: {exc}") from None
    meta = ModelMetadata.from_props({p.key: p.value for p in model.metadata_props}, src)
    if meta.precision != "fp32":
        raise ModelError(f"{src}: is already {meta.precision}; quantise the fp32 model")
    if not calib or not held_out:
        raise ModelError(f"{src}: int8 quantisation needs calibration and held-out inputs")
    with tempfile.TemporaryDirectory(prefix="undemon-quant-") as tmp:
        pre = Path(tmp) / "prepared.onnx"
        prepared, float_nodes, changed = _prepare(model, pre, options)
        onnx.save(prepared, str(pre))
        if changed:
            _check_same_function(str(src), str(pre), held_out[:1])
        q8 = Path(tmp) / "int8.onnx"
        try:
            quantize_static(str(pre), str(q8), _Reader(_input_name(prepared), calib), quant_format=QuantFormat.QDQ,
                            per_channel=options.per_channel,
                            activation_type=getattr(QuantType, _TYPES[options.activations]),
                            weight_type=getattr(QuantType, _TYPES[options.weights]),
                            calibrate_method=getattr(CalibrationMethod, _METHODS[options.method]),
                            nodes_to_exclude=float_nodes)
        except Exception as exc:  # noqa: BLE001 - onnxruntime raises assorted exception types here
            raise ModelError(f"{src}: int8 quantisation failed: {first_line(exc)}") from None
        qmodel = onnx.load(str(q8))
    int8_meta, data = _int8_file(qmodel, model, meta, options, calibration_note, dst.name)
    errors = compare_outputs(meta, _run_all(str(src), held_out), _run_all(data, held_out))
    atomic_write_bytes(dst, data)
    result = QuantizeResult(dst, int8_meta, errors, float_nodes, time.perf_counter() - t0)
    log(f"{dst.name}: {options.describe()}; {errors.describe()} [{result.seconds:.1f} s]")
    return result


def quantize_export(model_dir: str | os.PathLike[str], calib_dir: str | os.PathLike[str], *,
                    kinds: Sequence[str] = ("disp",), count: int = DEFAULT_CALIB_FRAMES,
                    held_out: int = DEFAULT_HELD_OUT, options: QuantizeOptions = QuantizeOptions(),
                    log: Callable[[str], None] = lambda _m: None) -> list[QuantizeResult]:
    """Write ``<kind>_int8.onnx`` beside each ``<kind>.onnx`` of an export folder and record them
    (file, hash, options, calibration, int8 vs fp32 errors) under ``"int8"`` in ``model.json``.

    Only the depth network is quantised by default: the pose network gained ~10% speed in int8
    for a ~2% translation difference (measured), which would eat the odometry's accuracy budget.

    Raises:
        ModelError: a model is missing or cannot be quantised. BadInputError: unusable
            calibration folder or image. OutputError: the folder cannot be written.
    """
    folder = Path(model_dir)
    results = []
    for kind in kinds:
        src = folder / MODEL_FILES[kind]
        if not src.is_file():
            raise ModelError(f"{folder}: no {MODEL_FILES[kind]} to quantise")
        meta = _metadata_of(src)
        frames = calibration_set(calib_dir, meta, count=count, held_out=held_out)
        log(f"{kind}: calibrating on {frames.describe()}")
        results.append(quantize_model(src, folder / INT8_FILES[kind], frames.calib, frames.held_out,
                                      options=options, calibration_note=frames.describe(), log=log))
    _record(folder, results, options)
    return results


def _metadata_of(path: Path) -> ModelMetadata:
    try:
        model = onnx.load(str(path))
    except Exception as exc:  # noqa: BLE001 - DecodeError, OSError, ...
        raise ModelError(f"{path}: not a readable ONNX model: {exc}") from None
    return ModelMetadata.from_props({p.key: p.value for p in model.metadata_props}, path)


def _record(folder: Path, results: Sequence[QuantizeResult], options: QuantizeOptions) -> None:
    """Add the int8 files to ``model.json`` (when the folder has one)."""
    summary_path = folder / MODEL_JSON
    if not summary_path.is_file():
        return
    try:
        summary = json.loads(summary_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ModelError(f"{summary_path}: not a readable model summary ({exc})") from None
    int8 = summary.get("int8", {}) if isinstance(summary.get("int8"), dict) else {}
    for r in results:
        data = r.path.read_bytes()
        int8[r.metadata.kind] = {"file": r.path.name, "sha256": hashlib.sha256(data).hexdigest(), "bytes": len(data),
                                 "quantization": options.describe(), "float_nodes": len(r.float_nodes),
                                 "error_vs_fp32": r.errors.as_dict()}
    summary["int8"] = int8
    atomic_write_text(summary_path, json.dumps(summary, indent=2) + "\n")
