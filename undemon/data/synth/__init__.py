"""Synthetic rectified stereo video of street scenes with exact ground truth (numpy + OpenCV, torch-free).

A street (mostly a narrow residential one like KITTI's: cars parked nose to tail on both sides,
houses behind front gardens, hedges, trees, street lights and sign posts; else 1-3 lanes a
direction, facades with gaps, parked and stopped cars, boxes, walls, road obstacles; sky at
infinity; sun shadows on the road) is ray-cast analytically and exactly for a KITTI-like rig
(1.65 m above the road, KITTI's intrinsics, baseline 0.54 m) at 10 Hz, and each drive's camera
has its own vignetting, blur, noise and JPEG compression (``undemon.data.synth.lens``; the depth
stays exact). The distribution is a preset (``undemon.data.synth.presets``):
``train`` (default) drives at 0-20 m/s with stops and starts, turns both ways down to a 15 m
radius, pitches and rolls over bumps, has exposure jumps and photographic textures from
scikit-image's bundled images (``undemon.data.synth.photo``, loaded at run time) beside the
procedural ones; ``heldout`` is the same distribution from disjoint random streams;
``heldout-wide`` lies outside the training range. Outputs: left/right images, per-pixel depth,
poses (with pitch and roll), sparse velodyne points, in the KITTI raw and odometry layouts (see
``undemon.data.synth.writer``).

Example::

    from undemon.data.synth import generate, make_sequence
    generate("out/synth", sequences=2, frames=20, height=128, width=256, seed=0)
    generate("out/heldout", sequences=2, frames=20, height=128, width=256, preset="heldout-wide")
    seq = make_sequence(seed=0, index=0, frames=20, height=128, width=256)
    frame = seq.render(5)            # .left, .right uint8 [H, W, 3], .depth float32 [H, W] (inf = sky)
"""

from undemon.data.synth.presets import DEFAULT_PRESET, PRESETS, SynthSettings, get_preset
from undemon.data.synth.render import render_frame
from undemon.data.synth.rig import BASELINE_M, CAMERA_HEIGHT_M, projection_matrices, synth_camera, velo_to_cam
from undemon.data.synth.sequence import SynthFrame, SynthSequence, make_sequence, render_sequence_frames
from undemon.data.synth.writer import DATE, LAYOUTS, SynthSummary, drive_folder, generate, split_sequences

__all__ = ["generate", "SynthSummary", "make_sequence", "SynthSequence", "SynthFrame", "render_frame",
           "render_sequence_frames",
           "synth_camera", "projection_matrices", "velo_to_cam", "BASELINE_M", "CAMERA_HEIGHT_M",
           "DATE", "LAYOUTS", "drive_folder", "split_sequences", "PRESETS", "DEFAULT_PRESET", "SynthSettings",
           "get_preset"]
