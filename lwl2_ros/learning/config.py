"""Configuration of the shared-latent models (`WaeConfig`, `AleConfig`) and of their training (`TrainConfig`).

Plain dataclasses validated in `__post_init__` (ConfigError naming the field and its valid range); `to_dict` /
`from_dict` round-trip through JSON, so checkpoints and model manifests carry them.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import ClassVar

from lwl2_ros.core.errors import ConfigError

METHODS = ("lwl2", "ale")
LADPP_ROBOT_FEATURES = ("hands", "q")


def check_int(obj: object, name: str, lo: int, hi: int) -> None:
    """Raise ConfigError unless `obj.name` is an integer in [lo, hi]."""
    value = getattr(obj, name)
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ConfigError(f"{type(obj).__name__}.{name} must be an integer in [{lo}, {hi}], got {value!r}")


def check_float(obj: object, name: str, lo: float, hi: float, *, lo_open: bool = False) -> None:
    """Raise ConfigError unless `obj.name` is a finite number in [lo, hi] ((lo, hi] with `lo_open`)."""
    value = getattr(obj, name)
    ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        bracket = "(" if lo_open else "["
        raise ConfigError(f"{type(obj).__name__}.{name} must be a finite number in {bracket}{lo}, {hi}], "
                          f"got {value!r}")
    setattr(obj, name, float(value))


def _choice(obj, name: str, choices: tuple[str, ...]) -> None:
    value = getattr(obj, name)
    if value not in choices:
        raise ConfigError(f"{type(obj).__name__}.{name} must be one of {choices}, got {value!r}")


def _from_dict(cls, d: dict):
    if not isinstance(d, dict):
        raise ConfigError(f"{cls.__name__}.from_dict expects a dict, got {type(d).__name__}")
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(d) - names - {"method"})
    if unknown:
        raise ConfigError(f"{cls.__name__}: unknown fields {unknown}; fields: {sorted(names)}")
    return cls(**{k: v for k, v in d.items() if k in names})


@dataclass
class WaeConfig:
    """The LWL² shared latent space: per domain a WAE (encoder Q, decoder P, latent discriminator d).

    Networks are ResNet MLPs: a tanh input layer to `width`, `blocks` residual tanh layers h + tanh(W h + b),
    then a linear output layer; the default blocks = 2 gives the paper's 3 hidden tanh layers.
    """

    method: ClassVar[str] = "lwl2"

    # 8: two arms need ~8 numbers (4-D held-out hands 177 mm, 8-D 128 mm at 2000 steps); the k-NN cost that grows
    # with z is kept down by the look-up's approximate search (knn_eps)
    latent_dim: int = 8
    width: int = 128  # hidden width of encoders and decoders
    blocks: int = 2  # residual blocks after the input layer
    discriminator_width: int = 64  # hidden width of the latent discriminators (WAE only)
    discriminator_blocks: int = 1
    beta: float = 1.0  # eq. 3 weight of the prior-matching term (WAE: adversarial JS; ALE: KL)
    lambda_consensus: float = 1.0  # eq. 4 weight (latent consensus on glue pairs)
    lambda_cross: float = 1.0  # eq. 5 weight (cross-domain reconstruction on glue pairs)
    lr: float = 1e-3  # Adam, encoders and decoders
    lr_discriminator: float = 5e-4  # Adam, discriminators
    lr_final_fraction: float = 0.1  # cosine decay of both rates to this fraction of their start at the end

    def __post_init__(self) -> None:
        check_int(self, "latent_dim", 1, 64)
        check_int(self, "width", 4, 4096)
        check_int(self, "blocks", 0, 32)
        check_int(self, "discriminator_width", 4, 4096)
        check_int(self, "discriminator_blocks", 0, 32)
        check_float(self, "beta", 0.0, 1e6)
        check_float(self, "lambda_consensus", 0.0, 1e6)
        check_float(self, "lambda_cross", 0.0, 1e6)
        check_float(self, "lr", 0.0, 1.0, lo_open=True)
        check_float(self, "lr_discriminator", 0.0, 1.0, lo_open=True)
        check_float(self, "lr_final_fraction", 0.0, 1.0)

    def to_dict(self) -> dict:
        return {"method": self.method, **asdict(self)}

    @classmethod
    def from_dict(cls, d: dict) -> WaeConfig:
        return _from_dict(cls, d)


@dataclass
class AleConfig(WaeConfig):
    """The ALE baseline (Yin et al.): per domain a VAE (Gaussian encoder, KL to N(0, I) weighted by `beta`),
    associated through the same consensus and cross losses; the discriminator fields are unused."""

    method: ClassVar[str] = "ale"


def model_config_from_dict(d: dict) -> WaeConfig:
    """WaeConfig or AleConfig, by the dict's "method" (default "lwl2")."""
    method = d.get("method", "lwl2") if isinstance(d, dict) else None
    if method not in METHODS:
        raise ConfigError(f"model config method must be one of {METHODS}, got {method!r}")
    return (AleConfig if method == "ale" else WaeConfig).from_dict(d)


def model_config_for(method: str, **overrides) -> WaeConfig:
    if method not in METHODS:
        raise ConfigError(f"method must be one of {METHODS}, got {method!r}")
    return (AleConfig if method == "ale" else WaeConfig)(**overrides)


@dataclass
class TrainConfig:
    """One training run: budget, batch mix, LA-DPP batches, evaluation, early stopping and checkpoints.

    Each step uses one paired (glue) mini-batch of `paired_batch_size` and one domain mini-batch of
    `batch_size` per domain (random, or LA-DPP when `ladpp`). The run ends after `steps`, after `minutes`
    of wall time (when set), or when the held-out glue cross-domain error has not improved for `patience`
    evaluations (0: never); the weights of the best evaluation are the ones kept.
    """

    steps: int = 12_000
    minutes: float | None = None  # wall-time budget; None: steps only
    batch_size: int = 256  # per domain
    paired_batch_size: int = 64
    generated_pair_fraction: float = 0.5  # share of each glue batch drawn from model pairs (when there are any)
    ladpp: bool = True
    ladpp_robot_features: str = "hands"  # "hands": eq. 14 hand positions + orientations; "q": z-scored q
    ladpp_oversample: float = 4.0  # LA-DPP picks each batch out of oversample × batch_size random candidates
    ladpp_beta: float = 100.0
    seed: int = 0
    holdout_fraction: float = 0.15  # of the glue pairs, by blocks of consecutive clip frames
    holdout_block_frames: int = 16
    domain_holdout: int = 2000  # held-out rows of each domain set (capped at a tenth of it)
    eval_every: int = 250
    patience: int = 16  # evaluations without improvement before stopping; 0 disables early stopping
    checkpoint_every: int = 2000
    log_every: int = 50
    threads: int = 2  # torch intra-op threads

    def __post_init__(self) -> None:
        check_int(self, "steps", 1, 100_000_000)
        if self.minutes is not None:
            check_float(self, "minutes", 0.0, 1e6, lo_open=True)
        check_int(self, "batch_size", 2, 1_000_000)
        check_int(self, "paired_batch_size", 1, 1_000_000)
        check_float(self, "generated_pair_fraction", 0.0, 1.0)
        if not isinstance(self.ladpp, bool):
            raise ConfigError(f"TrainConfig.ladpp must be True or False, got {self.ladpp!r}")
        _choice(self, "ladpp_robot_features", LADPP_ROBOT_FEATURES)
        check_float(self, "ladpp_oversample", 1.0, 1e3)
        check_float(self, "ladpp_beta", 0.0, 1e9, lo_open=True)
        check_int(self, "seed", 0, 2**32 - 1)
        check_float(self, "holdout_fraction", 0.0, 0.9)
        check_int(self, "holdout_block_frames", 1, 1_000_000)
        check_int(self, "domain_holdout", 0, 100_000_000)
        check_int(self, "eval_every", 1, 100_000_000)
        check_int(self, "patience", 0, 1_000_000)
        check_int(self, "checkpoint_every", 1, 100_000_000)
        check_int(self, "log_every", 1, 100_000_000)
        check_int(self, "threads", 1, 256)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> TrainConfig:
        return _from_dict(cls, d)
