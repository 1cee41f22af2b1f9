"""Generalised Charbonnier penalty rho(x) = (x^2 + eps^2)^alpha (paper section 3.5)."""

from __future__ import annotations

from torch import Tensor

__all__ = ["charbonnier"]


def charbonnier(x: Tensor, alpha: float = 0.45, eps: float = 1e-3) -> Tensor:
    """Elementwise (x^2 + eps^2)^alpha; rho(0) = eps^(2 alpha), ~|x|^(2 alpha) for |x| >> eps.

    A smooth, robust stand-in for |x| (alpha = 0.5); alpha < 0.5 is slightly non-convex.
    """
    return (x * x + eps * eps) ** alpha
