"""Semi-supervised training of a shared latent space (LWL² WAEs or the ALE VAEs) on one robot's dataset.

Each step draws a glue (paired) mini-batch and one mini-batch per domain (uniform, or LA-DPP when
`TrainConfig.ladpp`: robot poses on eq. 14 hand features or z-scored q, mocap rows on the 15-D features),
takes one Adam step of the encoders and decoders on the generator loss (losses.py) and, for the WAE, one
Adam step of the latent discriminators. Learning rates follow a cosine decay to `lr_final_fraction`.

Every `eval_every` steps the held-out glue cross-domain error (mocap → robot, rad) is measured; the best
weights are kept and training stops after `patience` evaluations without improvement, after `steps`, or after
`minutes`. Checkpoints are written every `checkpoint_every` steps and at the end (atomically; the final one
holds the best weights). Runs are seeded and, on the CPU with a fixed thread count, bit-for-bit repeatable.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn

from .checkpoint import Checkpoint, save_checkpoint
from .config import TrainConfig, WaeConfig
from .data import LadppBatches, MixedBatches, RandomBatches, Splits, TrainData, make_splits, robot_ladpp_features
from .evaluate import Evaluator
from .losses import Batch, discriminator_loss, generator_loss
from .wae import build_model

StepCallback = Callable[["Trainer", int, dict], None]  # (trainer, step, logs); raise to stop


@dataclass
class TrainResult:
    model: nn.Module  # best weights, eval mode
    checkpoint: Checkpoint
    steps: int  # steps taken
    best_step: int
    stopped_by: str  # "steps" | "minutes" | "early_stopping"
    seconds: float
    history: list[dict] = field(default_factory=list)  # one entry per evaluation


class Trainer:
    """Builds the model, optimisers, splits and samplers from a config; `fit` trains once."""

    def __init__(self, data: TrainData, model_config: WaeConfig, train_config: TrainConfig,
                 checkpoint_path: Path | None = None, show_progress: bool = False, console=None):
        self.data, self.model_config, self.cfg = data, model_config, train_config
        self.checkpoint_path = None if checkpoint_path is None else Path(checkpoint_path)
        self.show_progress, self.console = show_progress, console
        cfg = train_config
        torch.manual_seed(cfg.seed)
        self.model = build_model(15, len(data.joint_names), model_config)
        self.opt_gen = torch.optim.Adam(self.model.generator_parameters(), lr=model_config.lr)
        disc = self.model.discriminator_parameters()
        self.opt_disc = torch.optim.Adam(disc, lr=model_config.lr_discriminator) if disc else None
        self.splits: Splits = make_splits(data, cfg)
        self.zh = data.z_human(data.human)  # (K, 15) float32
        self.zr = data.z_robot(data.robot_q)  # (M, n)
        self.zph = data.z_human(data.paired_human)  # (N, 15)
        self.zpr = data.z_robot(data.paired_robot)  # (N, n)
        s = self.splits
        if cfg.ladpp:
            robot_feats = robot_ladpp_features(data, s.robot_train, cfg.ladpp_robot_features)
            self.samplers = {"robot": LadppBatches(s.robot_train, robot_feats, cfg.batch_size, cfg, salt=11),
                             "human": LadppBatches(s.human_train, data.human[s.human_train], cfg.batch_size, cfg,
                                                   salt=13)}
        else:
            self.samplers = {"robot": RandomBatches(s.robot_train, cfg.batch_size),
                             "human": RandomBatches(s.human_train, cfg.batch_size)}
        generated = data.paired_generated[s.paired_train]
        self.samplers["paired"] = MixedBatches(s.paired_train[~generated], s.paired_train[generated],
                                               cfg.paired_batch_size, cfg.generated_pair_fraction)
        self.evaluator = Evaluator(data, s)
        self.rng = np.random.default_rng([cfg.seed, 1])
        self.step_count = 0
        self.last_checkpoint_step: int | None = None

    # ------------------------------------------------------------------ one step
    def next_batch(self) -> tuple[Batch, dict[str, np.ndarray]]:
        idx = {k: self.samplers[k].batch(self.rng) for k in ("human", "robot", "paired")}
        return Batch(human=torch.from_numpy(self.zh[idx["human"]]), robot=torch.from_numpy(self.zr[idx["robot"]]),
                     paired_human=torch.from_numpy(self.zph[idx["paired"]]),
                     paired_robot=torch.from_numpy(self.zpr[idx["paired"]])), idx

    def _set_lr(self, fraction: float) -> None:
        c = self.model_config
        scale = c.lr_final_fraction + (1.0 - c.lr_final_fraction) * 0.5 * (1.0 + math.cos(math.pi * min(1.0, fraction)))
        for group in self.opt_gen.param_groups:
            group["lr"] = c.lr * scale
        if self.opt_disc is not None:
            for group in self.opt_disc.param_groups:
                group["lr"] = c.lr_discriminator * scale

    def train_step(self, fraction: float = 0.0) -> dict[str, float]:
        """One step at progress `fraction` ∈ [0, 1] of the schedule; returns the unweighted loss terms."""
        self._set_lr(fraction)
        batch, _ = self.next_batch()
        disc_params = self.model.discriminator_parameters()
        for p in disc_params:  # the generator step does not need gradients of d
            p.requires_grad_(False)
        out = generator_loss(self.model, batch)
        self.opt_gen.zero_grad(set_to_none=True)
        out.total.backward()
        self.opt_gen.step()
        for p in disc_params:
            p.requires_grad_(True)
        logs = {k: float(v.detach()) for k, v in out.terms.items()} | {"total": float(out.total.detach())}
        if self.opt_disc is not None:
            d_loss = discriminator_loss(self.model, out.codes)
            self.opt_disc.zero_grad(set_to_none=True)
            d_loss.backward()
            self.opt_disc.step()
            logs["disc"] = float(d_loss.detach())
        self.step_count += 1
        return logs

    # ------------------------------------------------------------------ checkpoints
    def make_checkpoint(self, metrics: dict, state: dict | None = None, optimizers: bool = True) -> Checkpoint:
        state_dicts = {"model": state if state is not None else self.model.state_dict()}
        if optimizers:
            state_dicts["optimizer_gen"] = self.opt_gen.state_dict()
            if self.opt_disc is not None:
                state_dicts["optimizer_disc"] = self.opt_disc.state_dict()
        return Checkpoint(method=self.model.method, robot=self.data.robot, joint_names=list(self.data.joint_names),
                          model_config=self.model_config.to_dict(), train_config=self.cfg.to_dict(),
                          statistics={k: v.to_dict() for k, v in self.data.stats.items()},
                          dims=dict(self.model.dims), state_dicts=state_dicts, step=self.step_count,
                          metrics=dict(metrics))

    def _save(self, metrics: dict, state: dict | None = None, optimizers: bool = True) -> Checkpoint:
        ckpt = self.make_checkpoint(metrics, state, optimizers)
        if self.checkpoint_path is not None:
            save_checkpoint(ckpt, self.checkpoint_path)
            self.last_checkpoint_step = self.step_count
        return ckpt

    # ------------------------------------------------------------------ the loop
    def fit(self, callback: StepCallback | None = None) -> TrainResult:
        """Train until the step budget, the time budget or early stopping; returns the best model."""
        cfg = self.cfg
        prev_threads, prev_det = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
        torch.set_num_threads(cfg.threads)
        torch.use_deterministic_algorithms(True)
        torch.manual_seed(cfg.seed + 1)  # prior samples and VAE noise
        started = time.perf_counter()
        budget = None if cfg.minutes is None else cfg.minutes * 60.0
        best = {"cross_rad": math.inf, "step": 0}
        best_state = copy.deepcopy(self.model.state_dict())
        history: list[dict] = []
        stale, stopped_by, ema = 0, "steps", {}
        bar = _ProgressBar(None if budget else cfg.steps, self.console) if self.show_progress else None
        self.model.train()
        try:
            while self.step_count < cfg.steps:
                elapsed = time.perf_counter() - started
                if budget is not None and elapsed >= budget:
                    stopped_by = "minutes"
                    break
                fraction = max(self.step_count / cfg.steps, 0.0 if budget is None else elapsed / budget)
                logs = self.train_step(fraction)
                ema = {k: v if k not in ema else 0.98 * ema[k] + 0.02 * v for k, v in logs.items()}
                step = self.step_count
                if step % cfg.eval_every == 0 or step == cfg.steps:
                    metrics = self.evaluator.quick(self.model)
                    history.append({"step": step, "seconds": time.perf_counter() - started, **metrics,
                                    **{f"loss_{k}": v for k, v in ema.items()}})
                    if metrics["cross_rad"] < best["cross_rad"]:
                        best = {"cross_rad": metrics["cross_rad"], "step": step}
                        best_state = copy.deepcopy(self.model.state_dict())
                        stale = 0
                    else:
                        stale += 1
                    logs = logs | {"val_cross_rad": metrics["cross_rad"]}
                if step % cfg.checkpoint_every == 0:
                    self._save(_summary(history, best))
                if bar is not None and (step % cfg.log_every == 0 or step == cfg.steps):
                    bar.update(step, ema, best["cross_rad"])
                if callback is not None:
                    callback(self, step, logs)
                if cfg.patience and stale >= cfg.patience:
                    stopped_by = "early_stopping"
                    break
        finally:
            if bar is not None:
                bar.close()
            torch.set_num_threads(prev_threads)
            torch.use_deterministic_algorithms(prev_det)
        if not history or history[-1]["step"] != self.step_count:
            metrics = self.evaluator.quick(self.model)
            history.append({"step": self.step_count, "seconds": time.perf_counter() - started, **metrics})
            if metrics["cross_rad"] < best["cross_rad"]:
                best = {"cross_rad": metrics["cross_rad"], "step": self.step_count}
                best_state = copy.deepcopy(self.model.state_dict())
        self.model.load_state_dict(best_state)
        self.model.eval()
        seconds = time.perf_counter() - started
        summary = _summary(history, best) | {"stopped_by": stopped_by, "train_seconds": seconds}
        ckpt = self._save(summary, best_state, optimizers=False)
        return TrainResult(self.model, ckpt, self.step_count, best["step"], stopped_by, seconds, history)


def _summary(history: list[dict], best: dict) -> dict:
    last = {k: v for k, v in history[-1].items() if not k.startswith("loss_")} if history else {}
    return {"best_step": best["step"], "best_cross_rad": best["cross_rad"], "last": last}


class _ProgressBar:
    """A rich progress bar with the running losses."""

    def __init__(self, total: int | None, console=None):
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self.progress = Progress(TextColumn("train"), BarColumn(bar_width=20), MofNCompleteColumn(),
                                 TimeElapsedColumn(), TextColumn("{task.fields[losses]}"), console=console,
                                 transient=False)
        self.task = self.progress.add_task("train", total=total, losses="")
        self.progress.start()

    def update(self, step: int, ema: dict, best: float) -> None:
        text = (f"rec h/r {ema['rec_human']:.2f}/{ema['rec_robot']:.2f}  prior h/r {ema['prior_human']:.2f}/"
                f"{ema['prior_robot']:.2f}  cons {ema['consensus']:.2f}  cross {ema['cross']:.2f}"
                + (f"  disc {ema['disc']:.2f}" if "disc" in ema else "") + f"  best val {best:.3f} rad")
        self.progress.update(self.task, completed=step, losses=text)

    def close(self) -> None:
        self.progress.stop()
