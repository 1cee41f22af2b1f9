"""KITTI file formats (numpy + OpenCV, torch-free): calibration, poses, velodyne, 16-bit PNG, splits.

Every reader raises ``undemon.errors.BadInputError`` naming the file and the problem; every
writer writes atomically (``undemon.atomic``). Conventions: docs/DESIGN.md section 8.
"""

from undemon.formats.calib import (
                                   camera_from_calibration,
                                   camera_from_cam_to_cam,
                                   camera_from_odometry_calib,
                                   find_calibration,
                                   read_cam_to_cam,
                                   read_object_calib,
                                   read_odometry_calib,
                                   read_velo_to_cam,
                                   stereo_from_projections,
                                   write_cam_to_cam,
                                   write_odometry_calib,
                                   write_velo_to_cam,
)
from undemon.formats.depth_png import read_depth_png, read_disparity_png, write_depth_png, write_disparity_png
from undemon.formats.poses import (
                                   format_kitti_pose_line,
                                   format_tum_line,
                                   quaternion_to_rotation,
                                   read_kitti_poses,
                                   read_tum,
                                   rotation_to_quaternion,
                                   write_kitti_poses,
                                   write_tum,
)
from undemon.formats.splits import PACKAGED_SPLITS, SplitEntry, packaged_split, read_split, write_split
from undemon.formats.velodyne import read_velodyne, write_velodyne

__all__ = [
    "read_odometry_calib", "write_odometry_calib", "read_cam_to_cam", "write_cam_to_cam",
    "read_velo_to_cam", "write_velo_to_cam", "stereo_from_projections", "camera_from_odometry_calib",
    "camera_from_cam_to_cam", "camera_from_calibration", "read_object_calib", "find_calibration",
    "read_kitti_poses", "write_kitti_poses", "format_kitti_pose_line", "format_tum_line", "read_tum", "write_tum",
    "rotation_to_quaternion", "quaternion_to_rotation",
    "read_velodyne", "write_velodyne",
    "write_depth_png", "read_depth_png", "write_disparity_png", "read_disparity_png",
    "SplitEntry", "read_split", "write_split", "packaged_split", "PACKAGED_SPLITS",
]
