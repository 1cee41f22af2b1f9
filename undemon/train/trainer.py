"""The training loop: single process or DDP under torchrun, exact resume, atomic checkpoints.

One step: DispNet on the left target frame -> 4-scale disparities; PoseNet on the snippet (target
first) -> T_{target->source}; ``UndemonLoss`` (spatial + temporal + smoothness + LR consistency);
with ``mirror_consistency`` > 0 the PoseNet also runs on the mirrored snippet, and the two motions'
disagreement is added (``undemon.losses.mirror_consistency``).
"""

from __future__ import annotations

import json
import signal
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any

import torch
from torch.nn.parallel import DistributedDataParallel
from torch.utils.data import DataLoader

from undemon.atomic import atomic_path, is_temp_file
from undemon.data.kitti_layout import find_snippets
from undemon.data.snippets import StereoSnippets
from undemon.errors import BadInputError, DivergenceError, OutputError
from undemon.losses import LossWeights, UndemonLoss
from undemon.losses.mirror_consistency import mirror_about_columns, mirror_consistency_loss
from undemon.snippet import target_first_order, target_index
from undemon.train.checkpoint import build_networks, load_checkpoint, save_checkpoint
from undemon.train.config import TrainConfig
from undemon.train.distributed import DistInfo, init_distributed, shutdown_distributed
from undemon.train.far_gradient import raise_far_gradient
from undemon.train.init_weights import ARCHITECTURE_KEYS, INIT_WITH_RESUME, InitWeights, at_training_size, check_shape
from undemon.train.precision import resolve_autocast_dtype
from undemon.train.run_log import IMAGES_PER_STEP
from undemon.train.sampler import ResumableDistributedSampler
from undemon.train.validate import validate_depth

__all__ = ["Trainer", "pick_device", "loss_weights", "format_step_line"]

LAST = "last.pt"


def pick_device(name: str) -> torch.device:
    """'auto' -> CUDA when present, else CPU."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name.startswith("cuda") and not torch.cuda.is_available():
        raise BadInputError(f"--device {name}: CUDA is not available on this machine")
    return torch.device(name)


def loss_weights(cfg: TrainConfig) -> LossWeights:
    """The loss configuration that a training config describes."""
    return LossWeights(spatial=cfg.appearance_weight, temporal=cfg.temporal_weight,
                       smoothness=cfg.smoothness_weight, lr_consistency=cfg.lr_consistency_weight,
                       use_lr_consistency=cfg.use_lr_consistency, charbonnier_alpha=cfg.charbonnier_alpha,
                       charbonnier_eps=cfg.charbonnier_eps, ssim_alpha=cfg.ssim_alpha,
                       full_resolution=cfg.full_res_loss, num_scales=cfg.loss_scales)


def format_step_line(step: int, steps: int, parts: dict[str, float], rate: float, learning_rate: float,
                     images_per_step: int, first_step_s: float | None = None) -> str:
    """One progress line: step, loss and its named parts (4 significant digits), speed, learning rate, ETA.

    ``first_step_s``: the line of a run's first step, whose time includes start-up (data, loss
    compilation): that time instead of a speed and an ETA.
    """
    detail = " ".join(f"{k} {v:.4g}" for k, v in parts.items() if k != "total")
    head = f"step {step}/{steps} [{100 * step / steps:5.1f}%] loss {parts['total']:.4g} ({detail})"
    if first_step_s is not None:
        return f"{head} first step {first_step_s:.1f} s (start-up included), learning rate {learning_rate:.3g}"
    eta_min = (steps - step) * images_per_step / max(rate, 1e-9) / 60
    return f"{head} {rate:.1f} img/s, learning rate {learning_rate:.3g}, eta {eta_min:.1f} min"


#: the options a resumed run takes from the command line (numerics-neutral); the others are the saved ones
RESUME_OPTIONS = frozenset({"threads", "log_every", "compile_loss"})


class Trainer:
    """Train on a KITTI raw / odometry root into ``run_dir`` (``step_%07d.pt`` + ``last.pt``)."""

    def __init__(self, cfg: TrainConfig, data_root: Path, run_dir: Path, resume: bool = False,
                 log: Callable[[str], None] | None = None, resume_steps: int | None = None,
                 init: InitWeights | None = None, given: Iterable[str] | None = None) -> None:
        """``resume``: continue from ``run_dir/last.pt`` with its saved config (``cfg`` gives only the
        device, and the threads, log interval and loss compilation named in ``given``, the options
        the user gave: all of them when None; any other given option that differs is reported as
        ignored; the precision stays the saved one);
        ``resume_steps`` changes the total number of steps of the resumed run, and moves the
        learning-rate halvings with it (None: keep). ``init``: start a new run from these weights
        (``undemon.train.init_weights``), with a fresh optimiser; ``cfg`` must have its network shape
        (``init_weights.check_shape``: BadInputError otherwise)."""
        if init is not None and resume:
            raise BadInputError(INIT_WITH_RESUME)
        self.data_root, self.run_dir = Path(data_root), Path(run_dir)
        self.device = pick_device(cfg.device)
        self.dist: DistInfo = init_distributed(self.device.type)
        if self.device.type == "cuda" and self.dist.enabled:
            self.device = torch.device("cuda", self.dist.local_rank)
        self.log = log if log is not None else (lambda msg: print(msg, file=sys.stderr, flush=True))
        state = None
        if resume:
            state, cfg = self._resumed_state_and_config(cfg, resume_steps, given)
        if init is not None:
            init = self._init_at_training_size(cfg, init)
        if cfg.freeze_disp and init is None and not resume:
            raise BadInputError("--freeze-disp keeps the DispNet's weights fixed: give them with --init "
                                "(a checkpoint or an exported model folder)")
        self.cfg = cfg
        if self.dist.is_main:
            self._check_writable()
        if self.device.type == "cpu":  # cfg.threads per process, else the cores shared among the processes
            torch.set_num_threads(cfg.threads or max(1, torch.get_num_threads() // self.dist.world_size))
        torch.manual_seed(cfg.seed)
        self._open_datasets(cfg)
        milestones = self._build_optimisation(cfg)
        self._load_start_weights(init, state, resume_steps, milestones)
        self._set_up_precision_and_processes(cfg)
        self.sampler = ResumableDistributedSampler(len(self.train_set), cfg.batch_size, cfg.seed,
                                                   self.dist.rank, self.dist.world_size)
        self._stop_signal: int | None = None

    def _resumed_state_and_config(self, cfg: TrainConfig, resume_steps: int | None,
                                  given: Iterable[str] | None) -> tuple[dict[str, Any], TrainConfig]:
        """(the state of ``run_dir/last.pt``, its saved config with what a resumed run may change from ``cfg``).

        Logs the given options that the saved config keeps. Raises BadInputError when there is no
        checkpoint to resume or it holds averaged weights (no optimiser state).
        """
        last = self.run_dir / LAST
        if not last.is_file():
            raise BadInputError(f"{last}: nothing to resume (no checkpoint in {self.run_dir})")
        state = load_checkpoint(last)
        if "optimizer" not in state:
            raise BadInputError(f"{last}: averaged weights, with no optimiser state to resume: "
                                f"start a new run from them with --init")
        saved = TrainConfig.from_dict(state["config"], str(last))
        if resume_steps is not None:
            saved.steps = int(resume_steps)
        saved.device = cfg.device
        named = set(RESUME_OPTIONS) if given is None else set(given)
        for key in RESUME_OPTIONS & named:  # numerics-neutral (within float rounding): may change on resume
            setattr(saved, key, getattr(cfg, key))
        ignored = sorted(k for k in named - RESUME_OPTIONS - {"steps", "device"}
                         if hasattr(saved, k) and getattr(saved, k) != getattr(cfg, k))
        if ignored:
            self.log("note: --resume keeps the run's saved options: " + ", ".join(
                f"--{k.replace('_', '-')} {getattr(cfg, k)} ignored (saved: {getattr(saved, k)})" for k in ignored))
        if "precision" not in state["config"]:  # written before --precision: fp32 on CPUs
            saved.precision = "auto" if self.device.type == "cuda" else "fp32"
        return state, saved.validate()

    def _init_at_training_size(self, cfg: TrainConfig, init: InitWeights) -> InitWeights:
        """The ``init`` weights for ``cfg``'s size and network shape (BadInputError otherwise), recorded in ``cfg``."""
        init, size_note = at_training_size(init, cfg.height, cfg.width, trains_pose=cfg.use_temporal)
        check_shape(init, {k: getattr(cfg, k) for k in ARCHITECTURE_KEYS})
        cfg.init, cfg.init_steps = init.source, init.step
        if size_note and self.dist.is_main:
            self.log(size_note)
        return init

    def _open_datasets(self, cfg: TrainConfig) -> None:
        """The training snippets, the validation drives (main process only; None without any), the rig."""
        self.train_set = StereoSnippets(find_snippets(self.data_root, cfg.snippet, "train", cfg.frame_step),
                                        cfg.height, cfg.width,
                                        augment=cfg.augment, seed=cfg.seed, cache_bytes=cfg.cache_mb << 20,
                                        wide_colours=cfg.colour_augment == "wide",
                                        sharpness=cfg.sharpness_augment, flip_about=cfg.flip_about,
                                        grey=cfg.grey_augment)
        val_sources = find_snippets(self.data_root, cfg.snippet, "val", cfg.frame_step)
        self.val_set = (StereoSnippets(val_sources, cfg.height, cfg.width, with_depth=True)
                        if val_sources and self.dist.is_main else None)
        self.camera, self.baseline, rigs = self.train_set.rig_at_training_size()
        if rigs > 1 and self.dist.is_main:
            self.log(f"{rigs} different cameras/baselines in the training set: each snippet is trained with "
                     f"its own; the checkpoint records the median (fx {self.camera.fx:.1f} px at "
                     f"{self.camera.width} wide, baseline {self.baseline:.4f} m)")

    def _build_optimisation(self, cfg: TrainConfig) -> list[int]:
        """The networks on the device, the Adam optimiser of those trained and the step schedule;
        returns the schedule's milestones (steps)."""
        disp, pose = build_networks(self._net_config())
        self.disp_net, self.pose_net = disp.to(self.device), pose.to(self.device)
        self.disp_net.requires_grad_(not cfg.freeze_disp)
        params = ([] if cfg.freeze_disp else list(self.disp_net.parameters())) + (
            list(self.pose_net.parameters()) if cfg.use_temporal else [])
        self.optimizer = torch.optim.Adam(params, lr=cfg.lr, betas=(cfg.beta1, cfg.beta2))
        milestones = sorted({max(1, int(round(m * cfg.steps))) for m in cfg.lr_milestones})
        self.scheduler = torch.optim.lr_scheduler.MultiStepLR(self.optimizer, milestones, gamma=cfg.lr_gamma)
        return milestones

    def _load_start_weights(self, init: InitWeights | None, state: dict[str, Any] | None,
                            resume_steps: int | None, milestones: list[int]) -> None:
        """Weights to start from: ``init``'s, or the resumed ``state``'s with its optimiser, schedule,
        random state and step (the halvings moved for a new total of ``resume_steps``)."""
        self.step = 0
        self._init_validation = init is not None
        if init is not None:
            self.disp_net.load_state_dict(init.disp_state, strict=True)
            if init.pose_state is not None:
                self.pose_net.load_state_dict(init.pose_state, strict=True)
        if state is not None:
            self.disp_net.load_state_dict(state["disp_net"])
            self.pose_net.load_state_dict(state["pose_net"])
            self.optimizer.load_state_dict(state["optimizer"])
            self.scheduler.load_state_dict(state["scheduler"])
            torch.set_rng_state(state["rng"]["torch"])
            self.step = int(state["step"])
            if resume_steps is not None:  # a new total: the halvings move to 3/5 and 4/5 of it
                self._reschedule(milestones)
        self._saved_step: int | None = self.step if state is not None else None  # step of run_dir/last.pt

    def _set_up_precision_and_processes(self, cfg: TrainConfig) -> None:
        """The loss, the autocast type, gradient scaler and memory format, and the DDP wrappers of the
        trained networks when several processes train."""
        self.loss_fn = UndemonLoss(loss_weights(cfg), compile=cfg.compile_loss)
        self.amp_dtype = resolve_autocast_dtype(cfg.precision, self.device, cuda_amp=cfg.amp)
        self.scaler = torch.amp.GradScaler("cuda", enabled=self.amp_dtype == torch.float16)
        self.memory_format = (torch.channels_last if cfg.channels_last and self.device.type == "cpu"
                              and self.amp_dtype == torch.bfloat16 else torch.contiguous_format)
        self.disp_net.to(memory_format=self.memory_format)
        self.disp_model: torch.nn.Module = self.disp_net
        self.pose_model: torch.nn.Module = self.pose_net
        if self.dist.enabled:
            ids = [self.device.index] if self.device.type == "cuda" else None
            if not cfg.freeze_disp:  # DDP wraps only a network with gradients to share
                self.disp_model = DistributedDataParallel(self.disp_net, device_ids=ids)
            if cfg.use_temporal:
                self.pose_model = DistributedDataParallel(self.pose_net, device_ids=ids)

    def _reschedule(self, milestones: list[int]) -> None:
        """Milestones of the scheduler set anew, and the learning rate the new schedule has now."""
        from collections import Counter

        self.scheduler.milestones = Counter(milestones)
        passed = sum(1 for m in milestones if m <= self.step)
        for group, base in zip(self.optimizer.param_groups, self.scheduler.base_lrs):
            group["lr"] = base * self.cfg.lr_gamma ** passed

    def _precision_name(self) -> str:
        names = {torch.bfloat16: "bf16 autocast", torch.float16: "fp16 autocast"}
        return names.get(self.amp_dtype, "fp32") + (", channels_last" if self.memory_format == torch.channels_last
                                                    else "")

    def _net_config(self) -> dict[str, Any]:
        cfg = self.cfg
        return {"height": cfg.height, "width": cfg.width, "width_mult": cfg.width_mult, "snippet": cfg.snippet,
                "min_channels": cfg.min_channels, "decoder_norm": cfg.decoder_norm,
                "pose_translation_scale": cfg.pose_translation_scale,
                "pose_width_mult": cfg.pose_width_mult if cfg.pose_width_mult is not None else cfg.width_mult}

    def _check_writable(self) -> None:
        try:
            self.run_dir.mkdir(parents=True, exist_ok=True)
            probe = self.run_dir / ".write-probe"
            probe.write_bytes(b"")
            probe.unlink()
        except OSError as exc:
            raise OutputError(f"{self.run_dir}: run folder cannot be written: {exc.strerror}") from None
        stale = [p for p in self.run_dir.iterdir() if is_temp_file(p)]  # a save cut short by a hard kill
        for p in stale:
            p.unlink(missing_ok=True)
        if stale:
            self.log(f"removed {len(stale)} unfinished checkpoint file(s) of an earlier run that was killed")

    # ------------------------------------------------------------------ steps
    def _batches(self) -> Iterator[dict[str, Any]]:
        """Batches from the current step on, epoch after epoch, in a replayable order."""
        bpe = self.sampler.batches_per_epoch
        epoch, start = divmod(self.step, bpe)
        while True:
            self.sampler.set_position(epoch, start)
            self.train_set.set_epoch(epoch)
            loader = DataLoader(self.train_set, batch_size=self.cfg.batch_size, sampler=self.sampler,
                                num_workers=self.cfg.num_workers, drop_last=True,
                                pin_memory=self.device.type == "cuda",
                                persistent_workers=False)
            yield from loader
            epoch, start = epoch + 1, 0

    def _forward_loss(self, batch: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        n = self.cfg.snippet
        c = target_index(n)
        left = batch["left"]
        with torch.autocast(self.device.type, dtype=self.amp_dtype or torch.float32,
                            enabled=self.amp_dtype is not None):
            with torch.set_grad_enabled(torch.is_grad_enabled() and not self.cfg.freeze_disp):
                disps = self.disp_model(left[:, c].contiguous(memory_format=self.memory_format))
            poses = poses_of_mirrored = None
            if self.cfg.use_temporal and self.step >= round(self.cfg.stereo_warmup * self.cfg.steps):
                order = target_first_order(n)
                snippet = left[:, order].flatten(1, 2)                      # [B, 3n, H, W], target first
                if self.cfg.mirror_consistency > 0:  # one pass over the snippets and their mirrors
                    mirrored = mirror_about_columns(snippet, batch["K"][:, 0, 2])
                    poses, poses_of_mirrored = self.pose_model(torch.cat([snippet, mirrored])).chunk(2)
                else:
                    poses = self.pose_model(snippet)
        disps = [raise_far_gradient(d.float(), self.cfg.far_gradient_gain) for d in disps]
        poses = poses.float() if poses is not None else None
        total, parts = self.loss_fn(disps, batch, poses)
        if poses_of_mirrored is not None:
            mirror = mirror_consistency_loss(poses, poses_of_mirrored.float())
            total = total + self.cfg.mirror_consistency * mirror
            parts = {**parts, "total": total.detach(), "mirror": mirror.detach()}
        return total, parts

    def train_step(self, batch: dict[str, torch.Tensor]) -> dict[str, float]:
        batch = {k: v.to(self.device, non_blocking=True) for k, v in batch.items()}
        total, parts = self._forward_loss(batch)
        if not torch.isfinite(total):
            raise self._diverged(f"loss {float(total.detach())} at step {self.step + 1}")
        self.optimizer.zero_grad(set_to_none=True)
        self.scaler.scale(total).backward()
        self.scaler.step(self.optimizer)
        self.scaler.update()
        self.scheduler.step()
        self.step += 1
        return {k: float(v) for k, v in parts.items()}

    # ------------------------------------------------------------- checkpoints
    def state(self) -> dict[str, Any]:
        cam = self.camera
        return {"step": self.step, "config": self.cfg.to_dict(), "disp_net": self.disp_net.state_dict(),
                "pose_net": self.pose_net.state_dict(), "optimizer": self.optimizer.state_dict(),
                "scheduler": self.scheduler.state_dict(), "rng": {"torch": torch.get_rng_state()},
                "camera": {"fx": cam.fx, "fy": cam.fy, "cx": cam.cx, "cy": cam.cy, "width": cam.width,
                           "height": cam.height},
                "baseline_m": self.baseline}

    def _diverged(self, what: str) -> DivergenceError:
        """The error for a non-finite loss or weights; names the last good checkpoint (kept as it is)."""
        last = self.run_dir / LAST
        step = f" (step {self._saved_step})" if self._saved_step is not None else ""
        kept = f"the last good checkpoint {last}{step} is kept" if last.is_file() else "no checkpoint was written"
        return DivergenceError(f"training diverged: {what}; {kept}; lower --lr (now {self.cfg.lr:g}) and "
                               f"resume or restart")

    def save(self) -> Path | None:
        """Write ``step_%07d.pt`` and ``last.pt`` atomically (rank 0 only); prune old step files.

        Raises DivergenceError (and writes nothing) when a weight is not finite.
        """
        for name, net in (("disp_net", self.disp_net), ("pose_net", self.pose_net)):
            if not all(bool(torch.isfinite(p).all()) for p in net.parameters()):
                raise self._diverged(f"non-finite {name} weights at step {self.step}")
        if not self.dist.is_main:
            return None
        path = save_checkpoint(self.run_dir / f"step_{self.step:07d}.pt", self.state())
        with atomic_path(self.run_dir / LAST) as tmp:
            tmp.write_bytes(path.read_bytes())
        old = sorted(self.run_dir.glob("step_*.pt"))[:-self.cfg.keep_checkpoints]
        for p in old:
            p.unlink(missing_ok=True)
        self._saved_step = self.step
        return path

    def _append_log(self, record: dict[str, Any]) -> None:
        """One line of log.jsonl; ``time`` (Unix seconds) lets runs be compared at equal wall clock."""
        if self.dist.is_main:
            with open(self.run_dir / "log.jsonl", "a", encoding="utf-8") as handle:
                handle.write(json.dumps({**record, "time": round(time.time(), 2)}) + "\n")

    def _validate(self) -> None:
        """Depth metrics on the validation drives, logged (nothing without a validation set)."""
        if self.val_set is None:
            return
        metrics = validate_depth(self.disp_net, self.val_set, self.device, self.cfg.val_max_samples)
        if metrics is not None:
            self._append_log({"step": self.step, "val": metrics})
            self.log(f"val step {self.step}: " + " ".join(f"{k} {v:.3f}" for k, v in metrics.items()))

    # -------------------------------------------------------------------- run
    def _on_signal(self, signum: int, _frame: Any) -> None:
        self._stop_signal = signum

    def run(self, stop_at: int | None = None, time_budget_s: float | None = None) -> Path:
        """Train to ``cfg.steps``; returns ``run_dir/last.pt``. SIGINT/SIGTERM: checkpoint, then stop.

        ``stop_at`` (a step) and ``time_budget_s`` (seconds of this run) end the run early with a
        checkpoint; ``--resume`` continues it on the same schedule.
        """
        cfg = self.cfg
        started = time.perf_counter()
        previous = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            if self.dist.is_main:
                self.log(f"training {self.data_root} -> {self.run_dir}: {len(self.train_set)} snippets, "
                         f"{cfg.height}x{cfg.width}, batch {cfg.batch_size} x {self.dist.world_size} process(es), "
                         f"device {self.device} ({self._precision_name()}, {torch.get_num_threads()} threads), "
                         f"from step {self.step} to {cfg.steps}; a line after the first step, then every "
                         f"{cfg.log_every}")
                if cfg.compile_loss:  # torch.compile runs on the first call: minutes without a line otherwise
                    self.log("compiling the loss (torch.compile): the first step takes a few minutes; its line "
                             "follows")
            if self.dist.is_main and self._init_validation and cfg.init:
                self.log(f"weights from {cfg.init} ({cfg.init_steps} steps behind them); fresh optimiser")
                self._validate()
            t0, seen = time.perf_counter(), 0
            first_step = self.step + 1
            batches = self._batches()
            while self.step < cfg.steps:
                parts = self.train_step(next(batches))
                seen += cfg.batch_size * self.dist.world_size
                if self.step % cfg.log_every == 0 or self.step == cfg.steps or self.step == first_step:
                    rate = seen / max(time.perf_counter() - t0, 1e-9)
                    learning_rate = self.optimizer.param_groups[0]["lr"]
                    self._append_log({"step": self.step, "learning_rate": learning_rate, "images_per_s": rate,
                                      IMAGES_PER_STEP: cfg.batch_size * self.dist.world_size, **parts})
                    if self.dist.is_main:
                        first = time.perf_counter() - t0 if self.step == first_step else None
                        self.log(format_step_line(self.step, cfg.steps, parts, rate, learning_rate,
                                                  cfg.batch_size * self.dist.world_size, first))
                    t0, seen = time.perf_counter(), 0
                if self.step % cfg.checkpoint_every == 0 or self.step == cfg.steps:
                    self.save()
                if self.step % cfg.val_every == 0 or self.step == cfg.steps:
                    self._validate()
                out_of_time = time_budget_s is not None and time.perf_counter() - started >= time_budget_s
                if (stop_at is not None and self.step >= stop_at) or out_of_time:
                    if self.step % cfg.checkpoint_every:
                        self.save()
                    self.log(f"stopped at step {self.step} ({'time budget' if out_of_time else 'stop step'}); "
                             f"continue with --resume")
                    break
                if self._stop_signal is not None:
                    self.save()
                    name = signal.Signals(self._stop_signal).name
                    self.log(f"{name}: checkpoint saved at step {self.step}; continue with --resume")
                    raise KeyboardInterrupt
            return self.run_dir / LAST
        finally:
            for s, handler in previous.items():
                signal.signal(s, handler)
            shutdown_distributed(self.dist)
