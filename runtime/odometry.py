"""Streaming visual odometry: chain the pose network's relative poses into a trajectory.

Conventions (CONTRIBUTING.md): T_{t->s} maps points from camera t into camera s; camera-to-world
poses chain as C_{t+1} = C_t @ inv(T_{t->t+1}) with C_0 = I (world = camera 0; x right, y down,
z forward, metres).

Which estimate is used for each consecutive pair. The model sees windows of n frames
[k-c .. k-c+n-1] centred at k (c = target index, (n-1)//2) and returns T_{k->j} for the other
frames j of the window.

* Pair (k, k+1) for k >= c: T_{k->k+1} from the window centred at k.
* The first c pairs (before any window is centred there): from the first window (centred at c),
  C_c = T_{c->0} (so that C_0 = I) and C_j = T_{c->0} @ inv(T_{c->j}) for 0 < j < c. For n = 3
  this is the pair (0, 1) from inv(T_{1->0}), i.e. C_1 = T_{1->0}.
* The last pairs after the last window's centre k+1 (only when n >= 5): C_j = C_k @ inv(T_{k->j})
  from that last window, emitted by ``finish()``.

n = 2: windows [t, t+1], target t, T_{t->t+1} directly; n = 3: windows [t-1, t, t+1].
Memory is constant: only the last n prepared frames and the last window's poses are kept.

``both_directions`` (n >= 3): each pair (k, k+1) whose two neighbouring windows both exist takes
the mean (``mean_transform``) of T_{k->k+1} from the window centred at k and inv(T_{k+1->k}) from
the window centred at k+1; so pose k+1 is known one frame later, and the last pair of the stream,
which only the last window sees, comes from ``finish()``.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Iterator, Sequence
from itertools import islice
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from undemon.errors import BadInputError, ModelError, UndemonError
from undemon.runtime.transforms import invert_transform, mean_transform
from undemon.snippet import source_indices
from undemon.wording import counted

if TYPE_CHECKING:
    from undemon.runtime.inputs import FrameSequence

__all__ = ["PoseSource", "Odometry", "chain_trajectory", "check_frame_size", "check_frame_count",
           "check_sequence_length"]


def check_frame_count(count: int, snippet: int, name: object) -> None:
    """The one frame-count rule of odometry: a sequence needs at least ``snippet`` frames (the pose
    model's window, from its metadata). Raises BadInputError naming ``name`` (the folder, video,
    upload field or stream) for fewer; the CLI, the API and the server check it before any work."""
    if count < snippet:
        raise BadInputError(f"{name}: {counted(count, 'frame')}: the pose model needs at least {snippet}")


def check_sequence_length(seq: FrameSequence, snippet: int) -> None:
    """``check_frame_count`` of a folder or video before any work. A video's frame count is its
    container's estimate; where that falls short of ``snippet`` the frames are decoded and counted
    (at most ``snippet`` of them)."""
    count = seq.length
    if seq.video is not None and count < snippet:
        count = sum(1 for _ in islice(seq, snippet))
    check_frame_count(count, snippet, seq.source)


def check_frame_size(first: tuple[int, int] | None, frame: Any, name: str) -> tuple[int, int] | None:
    """The sequence's frame size (width, height): ``first``, or this frame's when it is the first
    array. Raises BadInputError naming ``name`` for a frame of another size: mixed sizes mean
    another camera or crop, and the poses would not chain (they are refused, never resized)."""
    shape = getattr(frame, "shape", None)
    if shape is None or len(shape) < 2:
        return first
    size = (int(shape[1]), int(shape[0]))
    if first is not None and size != first:
        raise BadInputError(f"{name}: frame is {size[0]}x{size[1]} but the sequence started at "
                            f"{first[0]}x{first[1]} (mixed sizes)")
    return first or size


class PoseSource(Protocol):
    """What ``Odometry`` needs from a pose estimator (``PoseNetSource``, or a stand-in in tests).

    Attributes:
        snippet: frames per window n.
        target_index: index c of the target frame in a window.
    """

    snippet: int
    target_index: int

    def prepare(self, frame: Any) -> Any:
        """Per-frame work done once (e.g. resize); the result is what windows hold."""

    def relative_poses(self, window: Sequence[Any]) -> np.ndarray:
        """[n-1, 4, 4] T_{target->source} for the window's sources in time order."""


class Odometry:
    """Feed frames one by one; get camera-to-world poses [4, 4] (float64) as they become known.

    ``push`` returns the poses determined by this frame, in frame order (an empty list while
    waiting for the first full window; two poses when the first window completes for n = 3;
    with ``both_directions`` each pose one frame later);
    ``finish`` returns the remaining ones. After ``finish`` exactly one pose per pushed frame has
    been returned, frame 0 = identity.
    """

    def __init__(self, source: PoseSource, both_directions: bool = False) -> None:
        self.source = source
        self.n = int(source.snippet)
        self.c = int(source.target_index)
        if self.n < 2 or not 0 <= self.c < self.n:
            raise BadInputError(f"invalid pose source: snippet {self.n}, target index {self.c}")
        if both_directions and self.c == 0:
            raise BadInputError(f"averaging both directions needs windows with a frame before the target; "
                                f"this pose model takes {self.n}-frame windows with target index {self.c}")
        self.both_directions = both_directions
        self._forward: np.ndarray | None = None  # both_directions: T_{k->k+1} of the last window's centre k
        self._window: deque[Any] = deque(maxlen=self.n)
        self.frames_pushed = 0
        self.poses_emitted = 0
        self._centre_pose: np.ndarray | None = None  # C_k of the last window's centre k
        self._next_pose: np.ndarray | None = None  # C_{k+1}, the last pose emitted by a window
        self._last_rel: dict[int, np.ndarray] = {}  # window index -> T_{k->j} of the last window
        self._finished = False
        self._size: tuple[int, int] | None = None

    def push(self, frame: Any, prepared: Any = None, name: str | None = None) -> list[np.ndarray]:
        """Add the next frame; returns the camera-to-world poses that became known.

        ``prepared``: ``source.prepare(frame)`` when the caller computed it already (on a worker
        thread, beside the network); None: computed here. A frame array of another size than the
        first is refused (``check_frame_size``; ``name`` names it, default "frame INDEX").
        """
        if self._finished:
            raise RuntimeError("Odometry.push after finish")
        self._size = check_frame_size(self._size, frame, name or f"frame {self.frames_pushed}")
        self._window.append(self.source.prepare(frame) if prepared is None else prepared)
        self.frames_pushed += 1
        out: list[np.ndarray] = []
        if self.frames_pushed == 1:
            out.append(np.eye(4))
        if self.frames_pushed >= self.n:
            out += self._process_window()
        self.poses_emitted += len(out)
        return out

    def finish(self, name: object = "the sequence") -> list[np.ndarray]:
        """Poses of the last frames that no window is centred before (n >= 5); ends the stream.

        Raises:
            BadInputError: fewer than n frames were pushed (``check_frame_count``, naming ``name``):
                for a stream whose length is known only at its end.
        """
        self._finished = True
        check_frame_count(self.frames_pushed, self.n, name)
        out: list[np.ndarray] = []
        if self.frames_pushed >= self.n:
            assert self._centre_pose is not None
            if self._forward is not None:  # both_directions: the last pair, seen by the last window only
                out.append(self._centre_pose @ invert_transform(self._forward))
            for j in range(self.c + 2, self.n):
                out.append(self._centre_pose @ invert_transform(self._last_rel[j]))
        self.poses_emitted += len(out)
        return out

    def _process_window(self) -> list[np.ndarray]:
        try:
            rel_list = np.asarray(self.source.relative_poses(list(self._window)), dtype=np.float64)
        except UndemonError as exc:
            first = self.frames_pushed - self.n
            exc.args = (f"{exc} (window of frames {first}..{first + self.n - 1})",)
            raise
        if not np.isfinite(rel_list).all():
            first = self.frames_pushed - self.n
            raise ModelError(f"non-finite relative poses for the window of frames {first}..{first + self.n - 1}")
        if rel_list.shape != (self.n - 1, 4, 4):
            raise BadInputError(f"pose source returned shape {rel_list.shape}, expected ({self.n - 1}, 4, 4)")
        sources = source_indices(self.n, self.c)
        rel = {j: rel_list[s] for s, j in enumerate(sources)}
        rel[self.c] = np.eye(4)
        out: list[np.ndarray] = []
        if self._centre_pose is None:  # first window, centred at frame c: frames 1..c from it
            centre = rel[0] if self.c > 0 else np.eye(4)  # C_c = T_{c->0}
            for j in range(1, self.c + 1):
                out.append(centre @ invert_transform(rel[j]))
        elif self.both_directions:  # pair (k-1, k): the previous window's forward, this one's backward
            assert self._forward is not None and self._centre_pose is not None
            step = mean_transform(np.stack([self._forward, invert_transform(rel[self.c - 1])]))
            centre = self._centre_pose @ invert_transform(step)  # C_k
            out.append(centre)
        else:  # the centre moved by one; C_k was emitted by the previous window
            centre = self._next_pose
        if self.both_directions:
            self._forward = rel[self.c + 1]  # T_{k->k+1}, averaged when the next window comes
        else:
            self._next_pose = centre @ invert_transform(rel[self.c + 1])  # C_{k+1}
            out.append(self._next_pose)
        self._centre_pose = centre
        self._last_rel = rel
        return out


def chain_trajectory(source: PoseSource, frames: Iterable[Any], both_directions: bool = False) -> Iterator[np.ndarray]:
    """All camera-to-world poses of ``frames`` (one per frame, frame 0 = identity), streamed."""
    odo = Odometry(source, both_directions)
    for frame in frames:
        yield from odo.push(frame)
    yield from odo.finish()
