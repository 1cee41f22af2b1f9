"""The snippet convention (torch-free): n frames in time order, target ``c = (n - 1) // 2``.

The pose network sees the frames target first, then the sources in time order
(CONTRIBUTING.md, "Snippets"): n=2 -> [0, 1]; n=3 -> [1, 0, 2]; n=5 -> [2, 0, 1, 3, 4].
Its output row k is T_{target->source} for ``source_indices(n)[k]``.
"""

from __future__ import annotations

__all__ = ["target_index", "source_indices", "target_first_order"]


def target_index(n: int) -> int:
    """Index of the target frame in a snippet of ``n`` >= 1 frames (time order)."""
    if n < 1:
        raise ValueError(f"a snippet has at least one frame, got {n}")
    return (n - 1) // 2


def source_indices(n: int, target: int | None = None) -> list[int]:
    """Indices of the source frames (every frame but the target), in time order.

    ``target``: the target index a model's metadata names [``target_index(n)``].
    """
    c = target_index(n) if target is None else int(target)
    return [i for i in range(n) if i != c]


def target_first_order(n: int, target: int | None = None) -> list[int]:
    """Frame indices in the pose network's input order: the target, then the sources in time order."""
    c = target_index(n) if target is None else int(target)
    return [c, *source_indices(n, c)]
