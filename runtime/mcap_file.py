"""One ROS 2 MCAP file, written atomically: what the runtime's MCAP sinks write through.

``McapFile(path, topics)`` opens at its first message a rosbag2 MCAP writer (rosbags, the ``ros``
extra: profile ros2, CDR messages, ros2msg schemas, the layout that ``ros2 bag`` records and
Foxglove reads) with one connection per topic, in a temporary folder beside ``path``
(``undemon.atomic.temp_folder``). ``finish`` (the run completed) closes it and renames the file onto
``path``; ``abort`` (an error, Ctrl-C) removes it and the folders made for it, so that a run that
stops leaves nothing half-written. Each message's MCAP log time is its stamp.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from undemon.atomic import temp_folder, write_failure
from undemon.errors import OutputError
from undemon.runtime.bag import ros_typestore

__all__ = ["McapFile"]


def _cannot_write(path: Path, exc: OSError) -> OutputError:
    return write_failure(path, exc) or OutputError(f"{path}: cannot write: {exc.strerror or exc}")


class McapFile:
    """The ROS 2 MCAP file ``path`` with the ``topics`` (topic -> message type), in that order.

    ``typestore``: rosbags' ROS 2 types (rosbags missing: BadInputError with the install line, here).
    """

    def __init__(self, path: str | os.PathLike[str], topics: Mapping[str, str]) -> None:
        self.path = Path(path)
        self.topics = dict(topics)
        self.typestore = ros_typestore()
        self.messages = 0
        self._folder: Path | None = None
        self._made: list[Path] = []  # the folders made for the file, deepest first
        self._writer: Any = None
        self._connections: dict[str, Any] = {}
        self._done = False

    def _open(self) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        self._made = [p for p in (self.path.parent, *self.path.parent.parents) if not p.exists()]
        self._folder = temp_folder(self.path)
        try:
            writer = Writer(self._folder / "bag", version=9, storage_plugin=StoragePlugin.MCAP)
            writer.open()
            self._writer = writer
            self._connections = {topic: writer.add_connection(topic, msgtype, typestore=self.typestore)
                                 for topic, msgtype in self.topics.items()}
        except OSError as exc:
            raise _cannot_write(self.path, exc) from None

    def write(self, topic: str, stamp_ns: int, message: Any) -> None:
        """``message`` (of the topic's type) on ``topic`` at log time ``stamp_ns``."""
        if self._done:
            raise RuntimeError(f"{self.path}: written after the end of the run")
        if self._writer is None:
            self._open()
        data = self.typestore.serialize_cdr(message, self.topics[topic])
        try:
            self._writer.write(self._connections[topic], int(stamp_ns), data)
        except OSError as exc:
            raise _cannot_write(self.path, exc) from None
        self.messages += 1

    def finish(self) -> None:
        """Close the file and rename it onto ``path`` (once; without messages: a file without any)."""
        if self._done:
            return
        if self._writer is None:
            self._open()
        assert self._folder is not None
        try:
            writer, self._writer = self._writer, None
            writer.close()
            built = self._folder / "bag" / "bag.mcap"
            with open(built, "rb") as handle:
                os.fsync(handle.fileno())
            os.replace(built, self.path)
        except OSError as exc:
            raise _cannot_write(self.path, exc) from None
        finally:
            self._remove()
        self._done = True

    def abort(self) -> None:
        """Without ``finish``: remove the unfinished file and the (empty) folders made for it."""
        if self._writer is not None:
            writer, self._writer = self._writer, None
            with contextlib.suppress(Exception):
                writer.abort()
        self._remove()
        if not self._done:
            for folder in self._made:
                with contextlib.suppress(OSError):
                    folder.rmdir()
        self._done = True

    def _remove(self) -> None:
        folder, self._folder = self._folder, None
        if folder is not None:
            shutil.rmtree(folder, ignore_errors=True)
