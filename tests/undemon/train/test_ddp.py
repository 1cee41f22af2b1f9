"""Two CPU processes with gloo (as torchrun launches them) end with identical weights."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import torch

WORKER = """
import sys, torch
from undemon.train.config import TrainConfig
from undemon.train.trainer import Trainer
root, run, out = sys.argv[1:4]
cfg = TrainConfig(height=128, width=256, width_mult=1/16, min_channels=4, batch_size=1, steps=3, lr=1e-3,
                  checkpoint_every=3, val_every=1000, log_every=1, device="cpu", threads=1).validate()
trainer = Trainer(cfg, root, run, log=lambda _: None)
assert trainer.dist.world_size == 2
first_index = next(iter(trainer.sampler))
trainer.run()
torch.save({"disp": trainer.disp_net.state_dict(), "pose": trainer.pose_net.state_dict(),
            "first_index": first_index}, out)
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_two_process_gloo_training_keeps_ranks_identical(tiny_kitti_raw: Path, tmp_path: Path) -> None:
    port = str(free_port())
    procs = []
    for rank in range(2):
        env = {**os.environ, "RANK": str(rank), "LOCAL_RANK": str(rank), "WORLD_SIZE": "2",
               "MASTER_ADDR": "127.0.0.1", "MASTER_PORT": port, "OMP_NUM_THREADS": "1"}
        procs.append(subprocess.Popen([sys.executable, "-c", WORKER, str(tiny_kitti_raw), str(tmp_path / "run"),
                                       str(tmp_path / f"rank{rank}.pt")], env=env,
                                      stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True))
    for p in procs:
        _, err = p.communicate(timeout=240)
        assert p.returncode == 0, err[-2000:]
    r0 = torch.load(tmp_path / "rank0.pt", weights_only=True)
    r1 = torch.load(tmp_path / "rank1.pt", weights_only=True)
    assert r0["first_index"] != r1["first_index"]  # the ranks saw different data
    for net in ("disp", "pose"):
        for key, value in r0[net].items():
            torch.testing.assert_close(value, r1[net][key], rtol=0, atol=0)
    # only rank 0 writes checkpoints and the log
    assert (tmp_path / "run" / "last.pt").is_file()
    records = [json.loads(line) for line in (tmp_path / "run" / "log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in records if "total" in r] == [1, 2, 3]
