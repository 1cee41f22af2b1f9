"""``--init``: a run starts from a checkpoint's or an exported model folder's weights."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import onnxruntime as ort
import pytest
import torch
from click.testing import CliRunner

from undemon.cli.train import main as train_main
from undemon.errors import BadInputError, ModelError
from undemon.export.wrappers import DispExport, PoseExport
from undemon.train.checkpoint import build_networks, load_checkpoint
from undemon.train.config import TrainConfig
from undemon.train.init_weights import load_init
from undemon.train.trainer import Trainer

ROOT = Path(__file__).resolve().parents[3]
BUNDLED = ROOT / "models" / "default"


def _onnx(path: Path, x: np.ndarray) -> np.ndarray:
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    return session.run(None, {session.get_inputs()[0].name: x})[0]


def _torch_outputs(disp: torch.nn.Module, pose: torch.nn.Module, image: np.ndarray, snippet: np.ndarray):
    with torch.no_grad():
        return (DispExport(disp).eval()(torch.from_numpy(image)).numpy(),
                PoseExport(pose).eval()(torch.from_numpy(snippet)).numpy())


def _inputs(config: dict, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    h, w, n = int(config["height"]), int(config["width"]), int(config["snippet"])
    return (rng.random((1, 3, h, w), dtype=np.float32), rng.random((1, 3 * n, h, w), dtype=np.float32))


@pytest.mark.parametrize("folder", [BUNDLED], ids=["bundled-default"])
def test_the_bundled_models_weights_reproduce_its_onnx_outputs(folder: Path) -> None:
    init = load_init(folder)
    summary = json.loads((folder / "model.json").read_text())
    config = summary["config"]
    assert init.net_config["width_mult"] == config["width_mult"]
    assert init.step == config.get("init_steps", 0) + summary["step"] > summary["step"] > 0  # steps add up
    disp, pose = build_networks(init.net_config)
    disp.load_state_dict(init.disp_state)
    pose.load_state_dict(init.pose_state)
    image, snippet = _inputs(init.net_config)
    disp_t, pose_t = _torch_outputs(disp, pose, image, snippet)
    disp_o, pose_o = _onnx(folder / "disp.onnx", image), _onnx(folder / "pose.onnx", snippet)
    assert np.abs(disp_o).max() > 1e-4 and np.abs(pose_o).max() > 1e-4  # not an all-zero comparison
    np.testing.assert_allclose(disp_t, disp_o, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(pose_t, pose_o, rtol=1e-4, atol=1e-6)
    # a random network does not: the comparison can fail
    torch.manual_seed(1)
    other, _ = build_networks(init.net_config)
    assert np.abs(_torch_outputs(other, pose, image, snippet)[0] - disp_o).max() > 1e-3


def test_trainer_starts_from_an_exported_folder(tiny_model_dir: Path, tiny_kitti_raw: Path, tmp_path: Path) -> None:
    """Before its first step, a run with ``--init`` computes what the folder's ONNX files compute."""
    init = load_init(tiny_model_dir)
    cfg = TrainConfig(**init.net_config, batch_size=2, steps=2, val_every=1000, checkpoint_every=2, log_every=1,
                      device="cpu", threads=1).validate()
    trainer = Trainer(cfg, tiny_kitti_raw, tmp_path / "run", log=lambda _: None, init=init)
    image, snippet = _inputs(init.net_config, seed=3)
    disp_t, pose_t = _torch_outputs(trainer.disp_net, trainer.pose_net, image, snippet)
    np.testing.assert_allclose(disp_t, _onnx(tiny_model_dir / "disp.onnx", image), rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(pose_t, _onnx(tiny_model_dir / "pose.onnx", snippet), rtol=1e-4, atol=1e-6)
    assert trainer.optimizer.state_dict()["state"] == {}  # a fresh optimiser
    trainer.run()
    state = load_checkpoint(tmp_path / "run" / "last.pt")
    assert state["step"] == 2 and state["config"]["init"] == str(tiny_model_dir)
    assert state["config"]["init_steps"] == 3  # the tiny checkpoint's own step count
    # and a run from that checkpoint adds its steps on top
    assert load_init(tmp_path / "run" / "last.pt").step == 5


def test_init_refuses_another_network(tiny_model_dir: Path, tiny_kitti_raw: Path, tmp_path: Path) -> None:
    """The Trainer's one check of the shape, the same line through the API and the command."""
    init = load_init(tiny_model_dir)
    cfg = TrainConfig(**{**init.net_config, "height": 256}, steps=2, device="cpu", threads=1).validate()
    with pytest.raises(BadInputError) as api:
        Trainer(cfg, tiny_kitti_raw, tmp_path / "run", log=lambda _: None, init=init)
    assert str(api.value) == (f"{tiny_model_dir}: --init weights are 128x256, not 256x256: the pose network's "
                              f"fully connected layer fixes its input size; train at 128x256, or train the depth "
                              f"network alone at 256x256 with --stereo-only")
    result = CliRunner().invoke(train_main, ["--data", str(tiny_kitti_raw), "--out", str(tmp_path / "run"),
                                             "--steps", "2", "--threads", "1", "--device", "cpu",
                                             "--init", str(tiny_model_dir), "--height", "256"])
    assert result.exit_code == 2 and result.output.strip().splitlines()[-1] == f"error: {api.value}"
    # every option that differs, in one line
    cfg = TrainConfig(**{**init.net_config, "width_mult": 0.25, "pose_width_mult": 0.125}, steps=2, device="cpu",
                      threads=1).validate()
    with pytest.raises(BadInputError, match=r"have width-mult 0.0625, not 0.25; pose-width-mult 0.0625, not 0.125: "
                                            r"leave these options out or give --width-mult 0.0625, "
                                            r"--pose-width-mult 0.0625$"):
        Trainer(cfg, tiny_kitti_raw, tmp_path / "run", log=lambda _: None, init=init)
    assert not (tmp_path / "run").exists()


def test_stereo_only_starts_the_depth_network_at_another_size(tiny_model_dir: Path, tiny_kitti_raw: Path,
                                                              tmp_path: Path) -> None:
    """The DispNet's weights run at any size: a --stereo-only run at 256x256 starts from the 128x256
    folder's depth network (the same weights), and says that the pose network cannot follow."""
    init = load_init(tiny_model_dir)
    cfg = TrainConfig(**{**init.net_config, "height": 256}, use_temporal=False, batch_size=2, steps=1,
                      val_every=1000, checkpoint_every=1, log_every=1, device="cpu", threads=1).validate()
    notes: list[str] = []
    trainer = Trainer(cfg, tiny_kitti_raw, tmp_path / "run", log=notes.append, init=init)
    for name, value in trainer.disp_net.state_dict().items():
        torch.testing.assert_close(value, init.disp_state[name], rtol=0, atol=0)
    assert any("pose network cannot take its 128x256 weights" in n for n in notes)
    image = np.random.default_rng(4).random((1, 3, 256, 256), dtype=np.float32)
    with torch.no_grad():  # the export of the folder at 256x256 computes the same
        disp_t = DispExport(trainer.disp_net).eval()(torch.from_numpy(image)).numpy()
    from undemon.export import export_checkpoint

    export_checkpoint(tiny_model_dir, tmp_path / "big", height=256, width=256)
    np.testing.assert_allclose(disp_t, _onnx(tmp_path / "big" / "disp.onnx", image), rtol=1e-4, atol=1e-6)
    trainer.run()
    assert load_checkpoint(tmp_path / "run" / "last.pt")["config"]["height"] == 256


def test_init_cli(tiny_checkpoint: Path, tiny_model_dir: Path, tiny_kitti_raw: Path, tmp_path: Path) -> None:
    runner = CliRunner()
    base = ["--data", str(tiny_kitti_raw), "--steps", "1", "--batch-size", "2", "--threads", "1", "--device", "cpu"]
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "a"), "--init", str(tiny_checkpoint)])
    assert result.exit_code == 0, result.output
    assert "weights from" in result.output and "3 steps behind them" in result.output
    state = load_checkpoint(tmp_path / "a" / "last.pt")
    assert state["config"]["width_mult"] == 0.0625 and state["config"]["init_steps"] == 3
    # a shape option that contradicts the weights: one line, exit 2 (a wider --width-mult widens instead:
    # test_widen.py)
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "b"), "--init", str(tiny_model_dir),
                                        "--width-mult", "0.03125"])
    assert result.exit_code == 2 and "width-mult 0.0625, not 0.03125" in result.output
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "b"), "--init", str(tiny_model_dir),
                                        "--height", "256"])
    assert result.exit_code == 2 and "are 128x256, not 256x256" in result.output
    assert not (tmp_path / "b").exists()
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "a"), "--init", str(tiny_checkpoint),
                                        "--resume"])
    assert result.exit_code == 2 and "use one of them" in result.output
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "c"), "--init", str(tmp_path / "nothing")])
    assert result.exit_code == 2 and "no such checkpoint or model folder" in result.output


def test_a_shape_in_the_config_file_counts_as_given(tiny_checkpoint: Path, tiny_kitti_raw: Path,
                                                    tmp_path: Path) -> None:
    """A network shape set in --config is checked against the --init weights as the same flag is
    (not silently replaced by the weights' shape), and a wider width in the file widens them."""
    runner = CliRunner()
    base = ["--data", str(tiny_kitti_raw), "--steps", "1", "--batch-size", "2", "--threads", "1", "--device", "cpu",
            "--init", str(tiny_checkpoint)]
    tall = tmp_path / "tall.toml"
    tall.write_text("height = 256\n")
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "a"), "--config", str(tall)])
    assert result.exit_code == 2 and "are 128x256, not 256x256" in result.output
    assert not (tmp_path / "a").exists()
    wide = tmp_path / "wide.toml"
    wide.write_text("[train]\nwidth_mult = 0.125\n")
    result = runner.invoke(train_main, [*base, "--out", str(tmp_path / "b"), "--config", str(wide)])
    assert result.exit_code == 0, result.output
    assert "widened from 0.0625 to 0.125" in result.output
    assert load_checkpoint(tmp_path / "b" / "last.pt")["config"]["width_mult"] == 0.125


def test_init_from_a_broken_folder_is_one_line(tiny_model_dir: Path, tmp_path: Path) -> None:
    broken = tmp_path / "broken"
    shutil.copytree(tiny_model_dir, broken)
    (broken / "pose.onnx").write_bytes(b"not onnx")
    with pytest.raises(ModelError, match="not a readable ONNX file"):
        load_init(broken)
    (broken / "model.json").write_text("{")
    with pytest.raises(ModelError, match="not a readable model summary"):
        load_init(broken)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ModelError, match="not a model folder"):
        load_init(empty)


def test_a_decoder_norm_network_continues_from_its_checkpoint_not_its_folder(tiny_kitti_raw: Path,
                                                                            tmp_path: Path) -> None:
    cfg = TrainConfig(height=128, width=256, width_mult=0.0625, min_channels=4, decoder_norm="group", batch_size=2,
                      steps=1, val_every=1000, checkpoint_every=1, log_every=1, device="cpu", threads=1).validate()
    Trainer(cfg, tiny_kitti_raw, tmp_path / "run", log=lambda _: None).run()
    init = load_init(tmp_path / "run" / "last.pt")
    assert init.net_config["decoder_norm"] == "group"
    disp, _ = build_networks(init.net_config)
    disp.load_state_dict(init.disp_state)  # the GroupNorm's parameters are in the checkpoint
    assert any(isinstance(m, torch.nn.GroupNorm) for m in disp.modules())
    from undemon.export import export_checkpoint

    export_checkpoint(tmp_path / "run" / "last.pt", tmp_path / "model")
    with pytest.raises(ModelError, match="without a decoder normalisation .* start from its checkpoint"):
        load_init(tmp_path / "model")
    with pytest.raises(BadInputError, match="--decoder-norm must be one of none, group"):
        TrainConfig(decoder_norm="batch").validate()


def test_the_commands_decoder_norm_choices_are_the_networks() -> None:
    from undemon.nets.disp_net import DECODER_NORMS

    option = next(p for p in train_main.params if p.name == "decoder_norm")
    assert tuple(option.type.choices) == DECODER_NORMS


def test_the_commands_colour_augment_choices_are_the_augmentations() -> None:
    from undemon.cli.train import main as train_main
    from undemon.data.augment import COLOUR_AUGMENTS
    option = next(p for p in train_main.params if p.name == "colour_augment")
    assert tuple(option.type.choices) == COLOUR_AUGMENTS
    with pytest.raises(BadInputError, match="--colour-augment must be one of paper, wide"):
        TrainConfig(colour_augment="strong").validate()
