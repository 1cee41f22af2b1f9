"""Evaluation with the paper's protocols (numpy only, never imports torch).

Depth: :mod:`~undemon.eval.depth_metrics` (metrics, Garg / Eigen crops, D1-all),
:mod:`~undemon.eval.velodyne_gt` (sparse ground truth from velodyne scans),
:mod:`~undemon.eval.depth_data` (KITTI ground truth and saved predictions).
Pose: :mod:`~undemon.eval.pose_metrics` (snippet ATE, Umeyama ATE, RPE),
:mod:`~undemon.eval.kitti_devkit` (t_err / r_err over 100..800 m), :mod:`~undemon.eval.alignment`.
Output: :mod:`~undemon.eval.tables`, :mod:`~undemon.eval.report` (JSON), :mod:`~undemon.eval.plots`
(trajectory figures). Reading predictions: :mod:`~undemon.eval.predictions`.
"""

from undemon.eval.alignment import umeyama
from undemon.eval.depth_metrics import (
                                        DEPTH_METRIC_KEYS,
                                        compute_depth_metrics,
                                        d1_all,
                                        eigen_crop_mask,
                                        evaluate_depth_maps,
                                        garg_crop_mask,
)
from undemon.eval.kitti_devkit import kitti_devkit_errors
from undemon.eval.pose_metrics import (
                                        POSE_METRIC_KEYS,
                                        ate_rmse,
                                        evaluate_trajectory,
                                        rpe,
                                        snippet_ate,
                                        snippet_rotation_error,
)
from undemon.eval.velodyne_gt import velodyne_to_depth_map

__all__ = ["DEPTH_METRIC_KEYS", "POSE_METRIC_KEYS", "compute_depth_metrics", "garg_crop_mask", "eigen_crop_mask",
           "evaluate_depth_maps", "d1_all", "velodyne_to_depth_map", "snippet_ate", "snippet_rotation_error",
           "umeyama", "ate_rmse", "rpe", "kitti_devkit_errors", "evaluate_trajectory"]
