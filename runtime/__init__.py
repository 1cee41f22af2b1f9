"""Torch-free inference: ONNX model bundles, depth, ego-motion, streaming odometry, writers.

Needs only numpy, onnxruntime and OpenCV. Typical use::

    from undemon.runtime import ModelBundle, DepthEstimator, read_image
    bundle = ModelBundle.load("export_dir", need=("disp",))
    result = DepthEstimator(bundle)(read_image("frame.png"))   # metres at input resolution
"""

from undemon.runtime.bundle import ModelBundle, OnnxModel, default_model_dir
from undemon.runtime.depth import DepthEstimator, DepthResult, estimate_depth
from undemon.runtime.image import read_image, to_network_input
from undemon.model_format import FORMAT_VERSION, ModelMetadata
from undemon.runtime.motion import PoseNetSource, estimate_motion
from undemon.runtime.odometry import Odometry, PoseSource, chain_trajectory
from undemon.runtime.transforms import invert_transform, pose_vec_to_mat

__all__ = ["ModelBundle", "OnnxModel", "default_model_dir", "DepthEstimator", "DepthResult", "estimate_depth",
           "read_image", "to_network_input", "FORMAT_VERSION", "ModelMetadata", "PoseNetSource", "estimate_motion",
           "Odometry", "PoseSource", "chain_trajectory", "invert_transform", "pose_vec_to_mat"]
