"""The far-gradient gain: values untouched, a far pixel's gradient raised, a near one's kept; in the trainer."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from undemon.errors import BadInputError
from undemon.nets.disp_net import DISP_MAX
from undemon.train.checkpoint import load_checkpoint
from undemon.train.far_gradient import REFERENCE_DISP, raise_far_gradient
from undemon.train.trainer import Trainer

from .test_trainer import tiny_config


def _sigmoid_head_slope(disp: float) -> float:
    """dd/dz of DISP_MAX * sigmoid(z), by autograd at the z that gives `disp`."""
    z = torch.logit(torch.tensor(disp / DISP_MAX, dtype=torch.float64)).requires_grad_()
    (DISP_MAX * torch.sigmoid(z)).backward()
    return float(z.grad)


def test_values_are_kept_and_far_gradients_are_raised_to_the_reference_slope() -> None:
    disp = torch.tensor([[[[0.01, 0.03, REFERENCE_DISP, 0.2]]]], dtype=torch.float64, requires_grad=True)
    out = raise_far_gradient(disp, max_gain=100.0)
    assert torch.equal(out.detach(), disp.detach())
    out.sum().backward()
    expected = [_sigmoid_head_slope(REFERENCE_DISP) / _sigmoid_head_slope(d) for d in (0.01, 0.03)]
    assert disp.grad[0, 0, 0, :2].tolist() == pytest.approx(expected, rel=1e-9)
    assert expected[0] > expected[1] > 2.0
    assert disp.grad[0, 0, 0, 2:].tolist() == [1.0, 1.0]  # at and above the reference: the paper's gradient


def test_the_gain_is_capped_and_one_is_the_paper() -> None:
    disp = torch.full((1, 2, 2, 2), 0.005, requires_grad=True)
    raise_far_gradient(disp, max_gain=3.0).sum().backward()
    assert torch.allclose(disp.grad, torch.full_like(disp, 3.0))
    assert raise_far_gradient(disp, max_gain=1.0) is disp


def test_training_with_the_gain_runs_and_is_kept_on_resume(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    Trainer(tiny_config(steps=2, far_gradient_gain=8.0), tiny_kitti_raw, tmp_path / "run", log=lambda _: None).run()
    assert load_checkpoint(tmp_path / "run" / "last.pt")["config"]["far_gradient_gain"] == 8.0
    with pytest.raises(BadInputError, match=r"--far-gradient-gain must be >= 1 \(1 = off\), got 0.5"):
        tiny_config(steps=2, far_gradient_gain=0.5)
