"""Input discovery as functions over ``undemon.runtime.sources`` (where the classes live):
``expand_inputs`` (``undemon-infer depth``'s PATHS) and ``open_sequence`` (a sequence)."""

from __future__ import annotations

import os
from collections.abc import Sequence

from undemon.formats.sequence import VIDEO_SUFFIXES, is_image_file, is_video_file, list_folder_images, natural_key
from undemon.runtime.sources import FrameSequence, InputItem, Inputs, VideoReader

__all__ = ["VIDEO_SUFFIXES", "natural_key", "is_image_file", "is_video_file", "list_folder_images",
           "InputItem", "expand_inputs", "VideoReader", "FrameSequence", "open_sequence"]


def expand_inputs(paths: Sequence[str | os.PathLike[str]]) -> list[InputItem]:
    """The input files of ``paths`` (files, folders, glob patterns), in order, each once (``Inputs``)."""
    return Inputs(paths).items()


def open_sequence(path: str | os.PathLike[str], topic: str | None = None,
                  camera_info_topic: str | None = None) -> FrameSequence:
    """The sequence at ``path`` as frame arrays (``FrameSequence.open``; ``sources.open_source``); a
    ROS 2 bag (``undemon.runtime.bag.is_bag``) as the ``RosBag`` of ``topic``, checked here
    (BadInputError: no such topic, listing the image topics; an unreadable bag)."""
    from undemon.runtime.bag import RosBag, is_bag

    if is_bag(path):
        bag = RosBag(path, topic, camera_info_topic)
        plan = bag.open()
        return FrameSequence(bag.path, [], None, plan.count, bag.path.parent, bag)
    return FrameSequence.open(path)
