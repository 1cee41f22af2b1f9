"""Torch-free inference: ONNX model bundles, depth, ego-motion, streaming odometry, writers.

Needs only numpy, onnxruntime (OpenVINO when installed) and OpenCV. Typical use::

    import undemon.runtime as ud
    model = ud.Model.load()                        # bundled model, fastest backend x precision
    depth = model.depth("frame.png").depth_m       # (H, W) metres, NaN = invalid
    poses = model.odometry("sequence_dir/").poses  # (N, 4, 4) camera-to-world, metres
"""

from undemon.camera import Camera
from undemon.model_format import FORMAT_VERSION, ModelMetadata
from undemon.runtime.api import Model, Trajectory
from undemon.runtime.bundle import ModelBundle, OnnxModel, default_model_dir
from undemon.runtime.depth import DepthEstimator, DepthResult, estimate_depth
from undemon.runtime.image import read_image, to_network_input
from undemon.runtime.motion import PoseNetSource, estimate_motion
from undemon.runtime.odometry import Odometry, PoseSource, chain_trajectory
from undemon.runtime.transforms import invert_transform, pose_vec_to_mat

__all__ = ["Model", "Trajectory", "Camera", "ModelBundle", "OnnxModel", "default_model_dir", "DepthEstimator",
           "DepthResult", "estimate_depth", "read_image", "to_network_input", "FORMAT_VERSION", "ModelMetadata",
           "PoseNetSource", "estimate_motion", "Odometry", "PoseSource", "chain_trajectory", "invert_transform",
           "pose_vec_to_mat"]
