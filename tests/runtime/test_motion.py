"""runtime/motion.py: stacking a window's frames for the pose network."""

from __future__ import annotations

import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.runtime.motion import stack_channels_last


def test_stacking_frames_channels_last_is_concatenate() -> None:
    rng = np.random.default_rng(0)
    frames = [rng.random((5, 7, 3), dtype=np.float32) for _ in range(3)]
    stacked = stack_channels_last(frames)
    assert stacked.shape == (5, 7, 9) and stacked.dtype == np.float32 and stacked.flags.c_contiguous
    np.testing.assert_array_equal(stacked, np.concatenate(frames, axis=2))
    view = np.ascontiguousarray(frames[0].transpose(2, 0, 1)).transpose(1, 2, 0)  # a strided view works too
    np.testing.assert_array_equal(stack_channels_last([view, frames[1]]),
                                  np.concatenate([frames[0], frames[1]], axis=2))
    with pytest.raises(BadInputError, match="differ in shape"):
        stack_channels_last([frames[0], frames[1][:4]])
