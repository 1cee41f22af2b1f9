"""Synthetic rectified stereo video of street scenes with exact ground truth (numpy + OpenCV, torch-free).

A street (road, facades at 6-16 m setbacks, parked cars, poles, trees, boxes, sky at infinity)
is ray-cast analytically for a KITTI-like rig (baseline 0.54 m) driving along it at 5-15 m/s,
10 Hz. Outputs: left/right images, per-pixel depth, poses, sparse velodyne points, in the KITTI
raw and odometry layouts (see ``undemon.data.synth.writer``).

Example::

    from undemon.data.synth import generate, make_sequence
    generate("out/synth", sequences=2, frames=20, height=128, width=256, seed=0)
    seq = make_sequence(seed=0, index=0, frames=20, height=128, width=256)
    frame = seq.render(5)            # .left, .right uint8 [H, W, 3], .depth float32 [H, W] (inf = sky)
"""

from undemon.data.synth.render import render_frame
from undemon.data.synth.rig import BASELINE_M, CAMERA_HEIGHT_M, projection_matrices, synth_camera, velo_to_cam
from undemon.data.synth.sequence import SynthFrame, SynthSequence, make_sequence, render_sequence_frames
from undemon.data.synth.writer import DATE, LAYOUTS, SynthSummary, drive_folder, generate, split_sequences

__all__ = ["generate", "SynthSummary", "make_sequence", "SynthSequence", "SynthFrame", "render_frame",
           "render_sequence_frames",
           "synth_camera", "projection_matrices", "velo_to_cam", "BASELINE_M", "CAMERA_HEIGHT_M",
           "DATE", "LAYOUTS", "drive_folder", "split_sequences"]
