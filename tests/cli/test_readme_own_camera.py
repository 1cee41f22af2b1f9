"""The README's "Your own stereo camera" walk-through runs as written, at small sizes: a plain
folder from the generator, fine-tuning the bundled model with --init, export, and the exported
model on held-out frames through undemon-infer and undemon-eval."""

from __future__ import annotations

import json
import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
#: the only changes to the README's commands: sizes (frames, pixels, steps)
SMALL = {"--frames 200": "--frames 4", "--frames 40": "--frames 4",
         "--height 256 --width 512": "--height 128 --width 256",
         "--steps 2000": "--steps 2 --batch-size 2", "000020.png": "000002.png"}


#: the walk-through's first line: it remembers the checkout and works in a folder of its own
SETUP = "checkout=$PWD && mkdir -p ~/undemon-rig && cd ~/undemon-rig"


def _walkthrough() -> list[str]:
    """The walk-through's commands after its set-up line (checked to be ``SETUP``)."""
    section = (ROOT / "README.md").read_text(encoding="utf-8").split("## Your own stereo camera", 1)[1]
    block = re.search(r"```bash\n(.*?)```", section.split("\n## ", 1)[0], re.S).group(1)
    lines = [ln.strip() for ln in block.splitlines() if ln.strip() and not ln.strip().startswith("#")]
    assert lines[0] == SETUP
    return lines[1:]


def _small(command: str) -> str:
    for big, small in SMALL.items():
        command = command.replace(big, small)
    return command


@pytest.mark.slow
def test_the_readme_walkthrough_runs_as_written(tmp_path: Path) -> None:
    commands = _walkthrough()
    assert [c.split()[0] for c in commands] == ["undemon-synth", "undemon-synth", "undemon-train", "undemon-export",
                                                "undemon-infer", "undemon-infer", "undemon-eval", "undemon-eval"]
    assert '--init "$checkout/models/default"' in commands[2]
    # "run from a checkout", in the folder the set-up line makes (here a temporary one)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")
    outputs = []
    for command in commands:
        small = _small(command)
        argv = [arg.replace("$checkout", str(ROOT)) for arg in shlex.split(small)]  # as the shell expands it
        proc = subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True,
                              timeout=1200)  # ~10 s each on 2 idle cores; generous for a loaded machine
        assert proc.returncode == 0, f"{small}\n{proc.stdout}\n{proc.stderr}"
        outputs.append(proc.stdout + proc.stderr)
    # fine-tuned from the bundled weights, on both drives, then exported and run
    assert f"weights from {ROOT / 'models' / 'default'}" in outputs[2] and "snippets" in outputs[2]
    meta = json.loads((tmp_path / "models" / "my_rig" / "model.json").read_text())
    assert meta["step"] == 2 and meta["config"]["init_steps"] > 0
    assert "calibration file" in outputs[4] and "my_rig_test/calib.yaml" in outputs[4]  # the rig's camera
    depth = np.load(tmp_path / "depth" / "000002_depth.npy")
    assert depth.shape == (128, 256) and np.isfinite(depth).any()
    assert len((tmp_path / "odo" / "poses_kitti.txt").read_text().splitlines()) == 4
    assert "ATE snip m" in outputs[6]
    assert "split plain, ground truth depth/ PNGs" in outputs[7] and "garg 80 m" in outputs[7]
