"""Exact rewrites of an exported disparity graph that make its int8 version fast and accurate (onnx).

The rewrites keep the float function (``export.quantize`` checks the rewritten fp32 graph
against the original, rtol 1e-4; measured max relative difference ~1e-6) and only change how
it is computed:

* ``pad_disparity_concats`` (used by default): the decoder convs that read
  ``concat(features, skip, up(disparity))`` have 18 / 66 / 130 input channels, which
  onnxruntime's int8 kernels run about 2x slower than multiples of 4 (one conv at 256x512:
  19.9 vs 8.7 ms); two zero channels after the disparity (and zero weight columns) fix that.
* ``split_disparity_convs`` (option): such a conv becomes
  ``conv(concat(features, skip)) + conv_d(up(disparity))``, so the disparity (fraction of width
  in (0, 0.3]) enters a float 2-channel conv instead of sharing the features' uint8 scale
  (range ~1-10: a handful of steps). Faster still (16 / 64 / 128 channels), but the int8 conv's
  output is then quantised before its ReLU, which cost more accuracy on the networks measured
  than the disparity's resolution gained.
* ``prune_sliced_head``: the output head computes left and right disparity and the graph
  slices the left one out; the head's conv keeps only the channel used.
* ``decompose_single_output_convs``: a 3x3 conv with one output channel becomes a 1x1 conv to
  9 channels (one per tap), a depthwise one-hot 3x3 conv (the shifts) and a sum: onnxruntime's
  conv kernels pad output channels to a block of 8-16, so the direct form costs as much as a
  16-output conv (measured 7.3 -> 4.0 ms at 256x512, one thread).

Measured and not used: ``conv3x3(nearest_up(x))`` as one conv with 4x outputs followed by
``DepthToSpace`` (slower in int8: DepthToSpace runs in float), and rescaling the disparity
before its concat (less accurate: per-channel weight scales then crush the disparity weights).
"""

from __future__ import annotations

import numpy as np
import onnx
from onnx import helper, numpy_helper

__all__ = ["pad_disparity_concats", "split_disparity_convs", "prune_sliced_head", "decompose_single_output_convs",
           "tensor_shapes"]


def _consumers(model: onnx.ModelProto) -> dict[str, list[onnx.NodeProto]]:
    out: dict[str, list[onnx.NodeProto]] = {}
    for node in model.graph.node:
        for name in node.input:
            out.setdefault(name, []).append(node)
    return out


def _producers(model: onnx.ModelProto) -> dict[str, onnx.NodeProto]:
    return {o: node for node in model.graph.node for o in node.output}


def _attr(node: onnx.NodeProto, name: str, default: object = None) -> object:
    for a in node.attribute:
        if a.name == name:
            return helper.get_attribute_value(a)
    return default


def _resize_mode(node: onnx.NodeProto) -> str:
    return (_attr(node, "mode", b"nearest") or b"nearest").decode()


def tensor_shapes(model: onnx.ModelProto) -> dict[str, list[int]]:
    """Static shapes of the graph's tensors (onnx shape inference); unknown ones are left out."""
    inferred = onnx.shape_inference.infer_shapes(model)
    shapes = {}
    for vi in list(inferred.graph.value_info) + list(inferred.graph.input) + list(inferred.graph.output):
        dims = [d.dim_value for d in vi.type.tensor_type.shape.dim]
        if dims and all(d > 0 for d in dims):
            shapes[vi.name] = dims
    for t in model.graph.initializer:
        shapes[t.name] = list(t.dims)
    return shapes


def _initializer(model: onnx.ModelProto, name: str) -> np.ndarray | None:
    for t in model.graph.initializer:
        if t.name == name:
            return numpy_helper.to_array(t)
    return None


def _add_initializer(model: onnx.ModelProto, name: str, value: np.ndarray) -> str:
    model.graph.initializer.append(numpy_helper.from_array(np.ascontiguousarray(value), name))
    return name


def _replace_nodes(model: onnx.ModelProto, old: onnx.NodeProto, new: list[onnx.NodeProto]) -> None:
    """Put ``new`` where ``old`` is (found by content: node objects held before are stale after)."""
    nodes = list(model.graph.node)
    at = nodes.index(old)
    del model.graph.node[:]
    model.graph.node.extend(nodes[:at] + new + nodes[at + 1:])


def _tidy(model: onnx.ModelProto) -> None:
    """Drop unused initializers and Constant nodes and the (now stale) inferred intermediate shapes."""
    used = {i for n in model.graph.node for i in n.input} | {o.name for o in model.graph.output}
    dead = [n for n in model.graph.node if n.op_type == "Constant" and n.output[0] not in used]
    for node in dead:
        _replace_nodes(model, node, [])
    keep = [t for t in model.graph.initializer if t.name in used]
    del model.graph.initializer[:]
    model.graph.initializer.extend(keep)
    del model.graph.value_info[:]


def _conv_copy(conv: onnx.NodeProto, inputs: list[str], output: str, name: str) -> onnx.NodeProto:
    node = helper.make_node("Conv", inputs, [output], name=name)
    node.attribute.extend(conv.attribute)
    return node


def split_disparity_convs(model: onnx.ModelProto) -> list[str]:
    """Split every conv that reads a concat holding a bilinearly upsampled tensor (the coarser
    disparity) into a conv on the other inputs plus a bias-free conv on that tensor, added.

    Works in place; returns the names of the new disparity convs (to be kept in float).
    """
    producers, consumers = _producers(model), _consumers(model)
    shapes = tensor_shapes(model)
    float_convs: list[str] = []
    for concat in [n for n in model.graph.node if n.op_type == "Concat"]:
        users = consumers.get(concat.output[0], [])
        if len(users) != 1 or users[0].op_type != "Conv" or users[0].input[0] != concat.output[0]:
            continue
        conv = users[0]
        if _attr(concat, "axis") != 1 or int(_attr(conv, "group", 1)) != 1:
            continue
        disp_idx = [i for i, name in enumerate(concat.input)
                    if name in producers and producers[name].op_type == "Resize"
                    and _resize_mode(producers[name]) == "linear"]
        weight = _initializer(model, conv.input[1])
        if len(disp_idx) != 1 or weight is None or any(n not in shapes for n in concat.input):
            continue
        idx = disp_idx[0]
        widths = [shapes[n][1] for n in concat.input]
        start, stop = sum(widths[:idx]), sum(widths[:idx + 1])
        keep = [c for c in range(weight.shape[1]) if not start <= c < stop]
        base = conv.name or conv.output[0]
        w_main = _add_initializer(model, f"{base}/W_features", weight[:, keep])
        w_disp = _add_initializer(model, f"{base}/W_disparity", weight[:, start:stop])
        others = [n for i, n in enumerate(concat.input) if i != idx]
        new_nodes: list[onnx.NodeProto] = []
        if len(others) == 1:
            features = others[0]
        else:
            features = concat.output[0]
            new_nodes.append(helper.make_node("Concat", others, [features], name=concat.name, axis=1))
        main_out, disp_out = f"{base}/features_out", f"{base}/disparity_out"
        main_inputs = [features, w_main] + list(conv.input[2:3])
        disp_name = f"{base}/DisparityConv"
        new_nodes += [_conv_copy(conv, main_inputs, main_out, f"{base}/FeatureConv"),
                      _conv_copy(conv, [concat.input[idx], w_disp], disp_out, disp_name),
                      helper.make_node("Add", [main_out, disp_out], [conv.output[0]], name=f"{base}/AddDisparity")]
        _replace_nodes(model, concat, [])
        _replace_nodes(model, conv, new_nodes)
        float_convs.append(disp_name)
    _tidy(model)
    return float_convs


def _scalar(model: onnx.ModelProto, name: str, producers: dict[str, onnx.NodeProto]) -> bool:
    """Whether ``name`` is a constant with a single element (initializer or Constant node)."""
    value = _initializer(model, name)
    if value is None and name in producers and producers[name].op_type == "Constant":
        value = numpy_helper.to_array(_attr(producers[name], "value"))
    return value is not None and value.size == 1


def _slice_channels(model: onnx.ModelProto, node: onnx.NodeProto) -> tuple[int, int] | None:
    """(start, stop) of a Slice that takes channels [start, stop) on axis 1 with step 1, else None."""
    producers = _producers(model)

    def const(name: str) -> np.ndarray | None:
        if not name:
            return None
        value = _initializer(model, name)
        if value is None and name in producers and producers[name].op_type == "Constant":
            value = numpy_helper.to_array(_attr(producers[name], "value"))
        return value

    starts, ends = const(node.input[1]), const(node.input[2])
    axes = const(node.input[3]) if len(node.input) > 3 else None
    steps = const(node.input[4]) if len(node.input) > 4 else None
    if starts is None or ends is None or starts.size != 1 or (axes is not None and axes.tolist() != [1]):
        return None
    if axes is None or (steps is not None and steps.tolist() != [1]):
        return None
    return int(starts[0]), int(ends[0])


#: ops that act on each channel alone when their other inputs are scalars (a head's tail)
_CHANNELWISE_OPS = ("Sigmoid", "Mul", "Add", "Sub", "Div", "Clip", "Max", "Min")


def prune_sliced_head(model: onnx.ModelProto) -> list[str]:
    """A graph output that is a channel slice of ``f(Conv(x))``, with ``f`` a chain of Sigmoid and
    elementwise ops with scalar operands (scale, offset, clamp) used nowhere else, gets a Conv that computes only
    those channels (in
    place; the Slice is removed). Returns the names of the pruned convs."""
    producers, consumers = _producers(model), _consumers(model)
    outputs = {o.name for o in model.graph.output}
    pruned = []
    for node in [n for n in model.graph.node if n.op_type == "Slice" and n.output[0] in outputs]:
        span = _slice_channels(model, node)
        chain, current = [], producers.get(node.input[0])
        while current is not None and current.op_type in _CHANNELWISE_OPS:
            if current.op_type == "Clip":
                if not all(_scalar(model, i, producers) for i in current.input[1:] if i):
                    break
            elif current.op_type != "Sigmoid" and not any(_scalar(model, i, producers) for i in current.input[1:]):
                break
            chain.append(current)
            data = [i for i in current.input[:2] if i and not _scalar(model, i, producers)]
            current = producers.get(data[0]) if len(data) == 1 or current.op_type in ("Sigmoid", "Clip") else None
        if span is None or current is None or current.op_type != "Conv" or not chain:
            continue
        tensors = [current.output[0]] + [c.output[0] for c in chain]
        if any(len(consumers.get(t, [])) != 1 for t in tensors):
            continue
        weight = _initializer(model, current.input[1])
        bias = _initializer(model, current.input[2]) if len(current.input) > 2 and current.input[2] else None
        start, stop = span
        if weight is None or not 0 <= start < stop <= weight.shape[0] or (len(current.input) > 2 and bias is None):
            continue
        base = current.name or current.output[0]
        current.input[1] = _add_initializer(model, f"{base}/W_kept", weight[start:stop])  # nodes edited in place
        if bias is not None:
            current.input[2] = _add_initializer(model, f"{base}/B_kept", bias[start:stop])
        chain[0].output[0] = node.output[0]  # the chain's last node now writes the graph output
        _replace_nodes(model, node, [])
        pruned.append(current.name)
    _tidy(model)
    return pruned


def decompose_single_output_convs(model: onnx.ModelProto) -> list[str]:
    """Rewrite each stride-1 k x k Conv with ONE output channel (zero 'same' padding) as
    ``Conv1x1(C -> k*k)`` (one channel per tap), a depthwise k x k conv with one-hot kernels
    (shifts each tap into place) and a sum over the taps. Same numbers up to float rounding,
    about 2x faster in onnxruntime, whose conv kernels pad the output channels to a block of 8-16.

    Works in place; returns the names of the new nodes (all float).
    """
    shapes = tensor_shapes(model)
    new_names: list[str] = []
    for conv in [n for n in model.graph.node if n.op_type == "Conv"]:
        weight = _initializer(model, conv.input[1])
        if weight is None or weight.shape[0] != 1 or weight.shape[2] != weight.shape[3] or weight.shape[2] < 2:
            continue
        k = int(weight.shape[2])
        if (list(_attr(conv, "pads", [0] * 4)) != [k // 2] * 4 or k % 2 == 0
                or list(_attr(conv, "strides", [1, 1])) != [1, 1] or list(_attr(conv, "dilations", [1, 1])) != [1, 1]
                or int(_attr(conv, "group", 1)) != 1 or conv.output[0] not in shapes):
            continue
        h, w = shapes[conv.output[0]][2:]
        taps = k * k
        base = conv.name or conv.output[0]
        w1 = weight[0].reshape(weight.shape[1], taps).T[:, :, None, None]  # [taps, C, 1, 1]
        one_hot = np.zeros((taps, 1, k, k), np.float32)
        one_hot[np.arange(taps), 0, np.arange(taps) // k, np.arange(taps) % k] = 1.0
        names = [f"{base}/TapConv", f"{base}/TapShift", f"{base}/TapReshape", f"{base}/TapSum"]
        nodes = [
            helper.make_node("Conv", [conv.input[0], _add_initializer(model, f"{base}/W_taps", w1.astype(np.float32))],
                             [f"{base}/taps"], name=names[0]),
            helper.make_node("Conv", [f"{base}/taps", _add_initializer(model, f"{base}/W_shift", one_hot)],
                             [f"{base}/shifted"], name=names[1], pads=[k // 2] * 4, group=taps),
            helper.make_node("Reshape", [f"{base}/shifted",
                                         _add_initializer(model, f"{base}/tap_shape",
                                                          np.array([1, taps, h * w], np.int64))],
                             [f"{base}/flat"], name=names[2]),
            helper.make_node("ReduceSum", [f"{base}/flat",
                                           _add_initializer(model, f"{base}/tap_axis", np.array([1], np.int64))],
                             [f"{base}/summed"], name=names[3], keepdims=1),
        ]
        bias = _initializer(model, conv.input[2]) if len(conv.input) > 2 and conv.input[2] else None
        shape_out = _add_initializer(model, f"{base}/out_shape", np.array([1, 1, h, w], np.int64))
        if bias is not None:
            nodes.append(helper.make_node("Reshape", [f"{base}/summed", shape_out], [f"{base}/summed4"],
                                          name=f"{base}/TapUnflatten"))
            nodes.append(helper.make_node("Add", [f"{base}/summed4",
                                                  _add_initializer(model, f"{base}/B_taps", bias.reshape(1, 1, 1, 1))],
                                          [conv.output[0]], name=f"{base}/TapBias"))
            names += [f"{base}/TapUnflatten", f"{base}/TapBias"]
        else:
            nodes.append(helper.make_node("Reshape", [f"{base}/summed", shape_out], [conv.output[0]],
                                          name=f"{base}/TapUnflatten"))
            names.append(f"{base}/TapUnflatten")
        _replace_nodes(model, conv, nodes)
        new_names += names
    _tidy(model)
    return new_names


def pad_disparity_concats(model: onnx.ModelProto, multiple: int = 4) -> list[str]:
    """Zero-pad the upsampled disparity entering a decoder concat so that the conv reading the
    concat gets a multiple of ``multiple`` input channels (its weights get zero columns there).

    Works in place; returns the names of the new Pad nodes.
    """
    producers, consumers = _producers(model), _consumers(model)
    shapes = tensor_shapes(model)
    added = []
    for concat in [n for n in model.graph.node if n.op_type == "Concat"]:
        users = consumers.get(concat.output[0], [])
        if len(users) != 1 or users[0].op_type != "Conv" or int(_attr(users[0], "group", 1)) != 1:
            continue
        conv = users[0]
        weight = _initializer(model, conv.input[1])
        idx = [i for i, n in enumerate(concat.input) if n in producers and producers[n].op_type == "Resize"
               and _resize_mode(producers[n]) == "linear"]
        if len(idx) != 1 or weight is None or any(n not in shapes for n in concat.input):
            continue
        pad = -weight.shape[1] % multiple
        if pad == 0:
            continue
        i = idx[0]
        stop = sum(shapes[n][1] for n in concat.input[:i + 1])
        zeros = np.zeros((weight.shape[0], pad) + weight.shape[2:], weight.dtype)
        base = conv.name or conv.output[0]
        conv.input[1] = _add_initializer(model, f"{base}/W_padded",
                                         np.concatenate([weight[:, :stop], zeros, weight[:, stop:]], axis=1))
        pads = _add_initializer(model, f"{base}/disparity_pads", np.array([0, 0, 0, 0, 0, pad, 0, 0], np.int64))
        padded = f"{concat.input[i]}_padded"
        name = f"{base}/PadDisparity"
        node = helper.make_node("Pad", [concat.input[i], pads], [padded], name=name, mode="constant")
        concat.input[i] = padded
        model.graph.node.insert(list(model.graph.node).index(concat), node)
        added.append(name)
    _tidy(model)
    return added
