"""Inference backends behind one session interface: onnxruntime (always) and OpenVINO (when installed).

Both read the same ONNX files of a model folder. A precision names the arithmetic:

* ``fp32``: the fp32 file (``disp.onnx``), float32 arithmetic (OpenVINO with its inference
  precision forced to f32: on CPUs with bf16 it would otherwise run bf16).
* ``bf16``: the fp32 file, run in bfloat16 by OpenVINO (AMX-BF16 / AVX512-BF16). onnxruntime's
  CPU provider has no bf16 path.
* ``int8``: the int8 QDQ file (``disp_int8.onnx``), run by either backend (OpenVINO on AMX-INT8 /
  VNNI; onnxruntime on VNNI kernels); OpenVINO keeps its remaining float ops in f32.

``choose(...)`` turns "auto" into the combination measured fastest (benchmarks/README.md) that this
CPU and this installation allow: OpenVINO int8 (when the folder has the int8 file), else OpenVINO
bf16 (when the CPU has AMX-BF16 or AVX512-BF16), else OpenVINO fp32; without OpenVINO, onnxruntime
int8, else fp32.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Protocol

import numpy as np

from undemon.backend_names import BACKENDS
from undemon.backend_names import CHOICES as BACKEND_CHOICES
from undemon.cpu import BF16_FLAGS, INT8_FLAGS, cpu_flags
from undemon.errors import BadInputError, ModelError, first_line
from undemon.precision import ARITHMETIC, CHOICES

__all__ = ["BACKENDS", "PRECISIONS", "Session", "Choice", "cpu_flags", "openvino_available", "choose",
           "open_backend_session", "OrtSession", "OpenVinoSession", "BF16_FLAGS", "INT8_FLAGS", "native_bf16"]

#: what a session computes in (``undemon.precision``)
PRECISIONS = ARITHMETIC
#: a test hook: set to "1" to act as if OpenVINO were not installed
NO_OPENVINO_ENV = "UNDEMON_NO_OPENVINO"


class Session(Protocol):
    """One network on one backend: ``run(x)`` -> named outputs."""

    path: Path
    backend: str
    precision: str
    input_name: str
    input_shape: tuple[int | str, ...]
    output_names: tuple[str, ...]
    #: the session takes its input channels-last natively (``run_channels_last`` copies nothing)
    channels_last: bool

    def run(self, x: np.ndarray, outputs: Sequence[str] | None = None) -> list[np.ndarray]:
        """The ``outputs`` (default: all) for the input ``x`` (float32, ``input_shape``)."""
        ...

    def run_channels_last(self, x: np.ndarray, outputs: Sequence[str] | None = None) -> list[np.ndarray]:
        """``run`` on the input given channels-last ([1, H, W, C]); cheapest where ``channels_last``."""
        ...

    def metadata(self) -> dict[str, str]:
        """The file's ``metadata_props``."""
        ...


def openvino_available() -> bool:
    """Whether the ``openvino`` package can be imported (without importing it)."""
    if os.environ.get(NO_OPENVINO_ENV) == "1":
        return False
    try:
        return importlib.util.find_spec("openvino") is not None
    except (ImportError, ValueError):
        return False


@dataclass(frozen=True)
class Choice:
    """The backend and precision a run uses, and why (one line)."""

    backend: str
    precision: str
    reason: str

    def line(self) -> str:
        """``backend: openvino, precision: int8 (why)``."""
        return f"backend: {self.backend}, precision: {self.precision} ({self.reason})"


def _has(flags: frozenset[str], wanted: Sequence[str]) -> list[str]:
    return [f for f in wanted if f in flags]


def native_bf16() -> bool:
    """Whether this CPU (under oneDNN's cap, ``undemon.cpu``) computes bf16 natively.

    Where it does not, a bf16 request is compiled with OpenVINO's f32 hint: what OpenVINO does by
    itself on a CPU without bf16, and the only hint a capped oneDNN compiles on one with it.
    """
    return bool(_has(cpu_flags(), BF16_FLAGS))


def choose(backend: str = "auto", precision: str = "auto", *, has_int8_file: bool = True,
           flags: frozenset[str] | None = None, openvino: bool | None = None) -> Choice:
    """Resolve "auto" backend and/or precision; check an explicit combination.

    Args:
        has_int8_file: the model folder has the int8 file of the network.
        flags: CPU flags (default: this CPU's); openvino: whether OpenVINO is installed (default: look).

    Raises:
        BadInputError: an unknown name, OpenVINO asked for but not installed, bf16 on onnxruntime,
            int8 without an int8 file.
    """
    if backend not in BACKEND_CHOICES:
        raise BadInputError(f"backend must be auto, {', '.join(BACKENDS)}; got {backend!r}")
    if precision not in CHOICES:
        raise BadInputError(f"precision must be auto, {', '.join(PRECISIONS)}; got {precision!r}")
    flags = cpu_flags() if flags is None else flags
    have_ov = openvino_available() if openvino is None else openvino
    bf16 = _has(flags, BF16_FLAGS)
    if backend == "openvino" and not have_ov:
        raise BadInputError("--backend openvino: the openvino package is not installed (pip install openvino)")
    if precision == "bf16" and backend == "onnxruntime":
        raise BadInputError("--precision bf16: onnxruntime's CPU provider has no bf16 path; use --backend openvino")
    if precision == "bf16" and not have_ov:
        raise BadInputError("--precision bf16 needs OpenVINO, which is not installed (pip install openvino)")
    if precision == "int8" and not has_int8_file:
        raise BadInputError("--precision int8: the model folder has no int8 file for this network "
                            "(undemon-export --int8); use --precision fp32 or auto")
    reasons = []
    if backend == "auto":
        backend = "openvino" if have_ov else "onnxruntime"
        reasons.append("openvino installed" if have_ov else "openvino not installed")
    if precision == "auto":
        if has_int8_file:
            precision = "int8"
            reasons.append("int8 file present")
        elif backend == "openvino" and bf16:
            precision = "bf16"
            reasons.append(f"no int8 file, CPU has {'/'.join(bf16)}")
        else:
            precision = "fp32"
            reasons.append("no int8 file" + ("" if backend == "onnxruntime" else ", CPU has no bf16"))
        int8_units = _has(flags, INT8_FLAGS)
        if precision == "int8":
            reasons.append(f"CPU has {'/'.join(int8_units)}" if int8_units else "CPU has no VNNI/AMX")
    if precision == "bf16" and not bf16:
        reasons.append("warning: this CPU has no native bf16 (AMX-BF16 / AVX512-BF16): emulated, slow")
    return Choice(backend, precision, "; ".join(reasons) if reasons else "as asked")


def _check_file(p: Path) -> None:
    if not p.is_file():
        raise ModelError(f"{p}: model file not found")
    if p.stat().st_size == 0:
        raise ModelError(f"{p}: model file is empty (0 bytes)")


class OrtSession:
    """onnxruntime CPU session (``undemon.runtime.session`` settings)."""

    backend = "onnxruntime"
    channels_last = False

    def __init__(self, path: str | os.PathLike[str], precision: str, threads: int | None = None,
                 spinning: bool = True) -> None:
        from undemon.runtime.session import open_session

        if precision == "bf16":
            raise BadInputError("onnxruntime's CPU provider has no bf16 path; use --backend openvino")
        self.path = Path(path)
        self.precision = precision
        self.session = open_session(self.path, threads, spinning=spinning)
        inp = self.session.get_inputs()
        self.input_name = inp[0].name if inp else ""
        self.input_names = tuple(i.name for i in inp)
        self.input_shape = tuple(inp[0].shape) if inp else ()
        self.output_names = tuple(o.name for o in self.session.get_outputs())

    def run(self, x: np.ndarray, outputs: Sequence[str] | None = None) -> list[np.ndarray]:
        names = list(outputs) if outputs is not None else list(self.output_names)
        return self.session.run(names, {self.input_name: np.ascontiguousarray(x, dtype=np.float32)})

    def run_channels_last(self, x: np.ndarray, outputs: Sequence[str] | None = None) -> list[np.ndarray]:
        return self.run(np.asarray(x).transpose(0, 3, 1, 2), outputs)

    def metadata(self) -> dict[str, str]:
        return dict(self.session.get_modelmeta().custom_metadata_map)


class OpenVinoSession:
    """OpenVINO CPU compiled model of an ONNX file (latency hint, one stream, ``threads`` threads).

    ``precision`` "fp32" and "int8" set the inference precision hint to f32 (for int8 files: the
    ops left in float), "bf16" to bf16 where the CPU has it natively (``native_bf16``), else f32.

    ``channels_last``: the input is taken as NHWC ([1, H, W, C]; OpenVINO's preprocessing turns it
    into the graph's NCHW inside the compiled model, folded into the first layer's reorder).
    None: channels-last for pose models (metadata kind "pose"): their input is 3n channels at full
    resolution (4.7 MB at 256x512), and reordering it from NCHW took a fifth of the network's
    time, for the same outputs to the bit (``benchmarks/runtime-2026-12-15/pose_input_layout.txt``).
    ``run`` still accepts NCHW input
    (transposed first: a copy); ``run_channels_last`` takes NHWC on every session.
    """

    backend = "openvino"

    def __init__(self, path: str | os.PathLike[str], precision: str, threads: int | None = None,
                 channels_last: bool | None = None) -> None:
        from undemon.runtime.session import default_threads

        if precision not in PRECISIONS:
            raise BadInputError(f"precision must be one of {', '.join(PRECISIONS)}, got {precision!r}")
        if threads is not None and threads < 1:
            raise BadInputError(f"threads must be >= 1, got {threads}")
        self.path = Path(path)
        self.precision = precision
        _check_file(self.path)
        core = _ov_core()
        try:
            model = _ov_onnx_frontend().convert(_ov_onnx_frontend().load(str(self.path)))
        except Exception as exc:  # noqa: BLE001 - OpenVINO raises RuntimeError with long texts
            raise ModelError(f"{self.path}: not a readable ONNX model (truncated or another format): "
                             f"{first_line(exc)}") from None
        self._meta = _ov_metadata(model) or _ort_metadata(self.path)
        if channels_last is None:
            channels_last = self._meta.get("kind") == "pose"
        rank = model.inputs[0].get_partial_shape().rank.get_length() if len(model.inputs) == 1 else 0
        self.channels_last = bool(channels_last) and rank == 4
        if self.channels_last:
            import openvino as ov
            from openvino.preprocess import PrePostProcessor

            ppp = PrePostProcessor(model)
            ppp.input().tensor().set_layout(ov.Layout("NHWC"))
            ppp.input().model().set_layout(ov.Layout("NCHW"))
            model = ppp.build()
        n_threads = int(threads) if threads else default_threads()
        # a session of fewer threads than cores shares the machine (Ray actors, runs side by side):
        # pinned, such sessions of several processes land on the same cores and run 2-3x slower
        # (benchmarks/openvino-pinning-2026-12-25/); one that takes every core keeps OpenVINO's pinning
        config = {"PERFORMANCE_HINT": "LATENCY", "NUM_STREAMS": "1", "INFERENCE_NUM_THREADS": str(n_threads),
                  "ENABLE_CPU_PINNING": n_threads >= default_threads(),
                  "INFERENCE_PRECISION_HINT": "bf16" if precision == "bf16" and native_bf16() else "f32"}
        try:
            compiled = core.compile_model(model, "CPU", config)
        except Exception as exc:  # noqa: BLE001
            raise ModelError(f"{self.path}: OpenVINO cannot compile this model: {first_line(exc)}") from None
        self._request = compiled.create_infer_request()
        inputs = compiled.inputs
        self.input_names = tuple(i.get_any_name() for i in inputs)
        self.input_name = self.input_names[0] if inputs else ""
        shape = tuple(int(d) for d in inputs[0].get_shape()) if inputs else ()
        self._tensor_shape = shape  # what infer() takes: NHWC when channels_last
        # input_shape is the graph's (NCHW), as on every session
        self.input_shape = (shape[0], shape[3], shape[1], shape[2]) if self.channels_last else shape
        # an output may carry several tensor names (after fusing QDQ nodes, the graph's own name is
        # not always the first): index every name, list the graph's (the one without a "/" path)
        self._outputs = {name: i for i, o in enumerate(compiled.outputs) for name in o.get_names()}
        self.output_names = tuple(min(o.get_names(), key=lambda n: ("/" in n, n)) for o in compiled.outputs)
        # one run at load: OpenVINO prepares its kernels on the first inference (tens of ms),
        # which belongs to loading, not to the first image
        self._request.infer({0: np.zeros(self._tensor_shape, np.float32)})

    def run(self, x: np.ndarray, outputs: Sequence[str] | None = None) -> list[np.ndarray]:
        if self.channels_last:
            x = np.asarray(x)
            if x.ndim == 4 and tuple(x.shape) != self._tensor_shape:  # NCHW given: to NHWC (a copy)
                x = x.transpose(0, 2, 3, 1)
        return self._infer(x, outputs)

    def run_channels_last(self, x: np.ndarray, outputs: Sequence[str] | None = None) -> list[np.ndarray]:
        """``run`` on an NHWC input [1, H, W, C] (float32)."""
        if self.channels_last:
            return self._infer(x, outputs)
        return self._infer(np.asarray(x).transpose(0, 3, 1, 2), outputs)

    def _infer(self, x: np.ndarray, outputs: Sequence[str] | None) -> list[np.ndarray]:
        names = list(outputs) if outputs is not None else list(self.output_names)
        # share_inputs: OpenVINO reads the array in place instead of copying it into its own tensor
        # first (faster for the 4.7 MB paper-size pose input: benchmarks/runtime-2026-12-15/
        # pose_input_layout.txt); safe, as infer() returns only when the run is over and the array
        # is not touched meanwhile
        result = self._request.infer({0: np.ascontiguousarray(x, dtype=np.float32)}, share_inputs=True)
        # copies: the request's output buffers are reused by the next run
        return [np.array(result[self._outputs[n]], dtype=np.float32, copy=True) for n in names]

    def metadata(self) -> dict[str, str]:
        return dict(self._meta)


@lru_cache(maxsize=1)
def _ov_core():  # noqa: ANN202 - openvino.Core, imported lazily
    """One OpenVINO core a process, keeping its compiled networks in ``compile_cache_dir()``."""
    import openvino as ov

    from undemon.runtime.compile_cache import compile_cache_dir

    core = ov.Core()
    folder = compile_cache_dir()
    if folder is not None:
        try:
            core.set_property({"CACHE_DIR": str(folder)})
        except Exception:  # noqa: BLE001 - a folder OpenVINO cannot use is no cache, not an error
            pass
    return core


@lru_cache(maxsize=1)
def _ov_onnx_frontend():  # noqa: ANN202 - openvino.frontend.FrontEnd, imported lazily
    """OpenVINO's ONNX reader alone: ``Core.read_model`` tries every frontend on a file that is not
    ONNX, and the TensorFlow one prints absl log lines on stderr; this one reads the same graph."""
    from openvino.frontend import FrontEndManager

    return FrontEndManager().load_by_framework("onnx")


def _ov_metadata(model) -> dict[str, str]:  # noqa: ANN001
    """``metadata_props`` of an ONNX file read by OpenVINO (its rt_info "framework" section)."""
    try:
        info = model.get_rt_info(["framework"])
        items = info.astype(dict) if hasattr(info, "astype") else dict(info)
    except Exception:  # noqa: BLE001 - older OpenVINO: no framework section
        return {}
    return {str(k): str(v.astype(str) if hasattr(v, "astype") else v) for k, v in items.items()}


def _ort_metadata(path: Path) -> dict[str, str]:
    """``metadata_props`` read by onnxruntime (for OpenVINO versions that do not expose them)."""
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_DISABLE_ALL
    opts.log_severity_level = 3
    try:
        session = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
    except Exception:  # noqa: BLE001 - OpenVINO read it; the metadata check reports the rest
        return {}
    return dict(session.get_modelmeta().custom_metadata_map)


def open_backend_session(path: str | os.PathLike[str], backend: str, precision: str,
                         threads: int | None = None) -> Session:
    """A ``Session`` on ``path`` with ``backend`` ("onnxruntime" / "openvino") in ``precision``.

    Raises:
        ModelError: unreadable file; BadInputError: an unknown or unavailable backend.
    """
    if backend == "onnxruntime":
        return OrtSession(path, precision, threads)
    if backend == "openvino":
        if not openvino_available():
            raise BadInputError("the openvino package is not installed (pip install openvino)")
        return OpenVinoSession(path, precision, threads)
    raise BadInputError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
