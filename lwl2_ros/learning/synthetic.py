"""The paper's synthetic experiments (§V-A, Fig. 2 and Fig. 3) with the LWL² building blocks.

Fig. 2 — one 2-D domain, uniform prior on [-1, 1]²: a WAE (ResNet MLPs with tanh, eq. 3 with L1 reconstruction
and adversarial prior matching) trained on a uniform data set and on an imbalanced one (half of the samples in
a small square), with uniform and with LA-DPP mini-batches. A WAE pushes the distribution of its training
batches onto the prior. With uniform batches of the imbalanced set the codes are distorted: the dense square is
stretched, the rest of the domain squeezed, the codes leave much of the prior square empty and a large share of
what the decoder makes of prior samples falls outside the domain. LA-DPP batches are spread over the support, and
the codes fill the prior square as they do for uniform data.

Fig. 3 — a 2-D domain X (it plays the human side) and a 3-D domain Y (the robot side) related by the smooth map
y = g(x) = (x1, x2, sin(πx1) cos(πx2)), 10 glue pairs and unpaired domain sets. The imbalanced sets are dense in
different places in the two domains (X near one corner, Y over the image of another), as a mocap set and a robot
pose set would be. Methods: a feed-forward net on the glue pairs only; the shared latent WAE (eq. 3–5,
`SharedLatentWAE` and `generator_loss`) on balanced sets, on imbalanced sets with uniform batches and with LA-DPP
batches. Transfer error: mean ‖P_y(Q_x(x)) − g(x)‖₂ on a held-out test set of x uniform over [-1, 1]².

LA-DPP batches come from `LadppBatchSampler` (greedy selection out of fresh random candidates). One such batch
costs ~10 ms for 128 points, more than a training step of these small nets, so each sampler draws a bank of
`ladpp_bank` batches once and every step takes one of them at random.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np
import torch
from torch import Tensor, nn

from lwl2_ros.core.data.ladpp import LadppBatchSampler
from lwl2_ros.core.errors import ConfigError

from .config import WaeConfig, check_float, check_int
from .losses import Batch, discriminator_bce, encoder_adversarial, generator_loss, l1_reconstruction
from .wae import DomainWAE, ResidualMLP, SharedLatentWAE
from .workers import check_jobs, run_tasks

StepFn = Callable[[str, int], None]  # (phase, steps just done): progress reports
METHODS = ("glue_only", "balanced", "imbalanced", "imbalanced_ladpp")


# ---------------------------------------------------------------- data
@dataclass(frozen=True)
class Square:
    """The axis-aligned square |x1 − c1| ≤ half, |x2 − c2| ≤ half inside the domain [-1, 1]²."""

    centre: tuple[float, float]
    half: float

    def __post_init__(self) -> None:
        c1, c2 = self.centre
        if not (0 < self.half <= 1 and abs(c1) + self.half <= 1 and abs(c2) + self.half <= 1):
            raise ConfigError(f"square centre {self.centre} with half side {self.half} must lie inside [-1, 1]²")

    def contains(self, x: np.ndarray) -> np.ndarray:
        """(n, 2) points → (n,) bool."""
        return np.all(np.abs(x - np.asarray(self.centre)) <= self.half, axis=1)

    @property
    def area_fraction(self) -> float:
        """Share of the domain [-1, 1]² covered by the square."""
        return (2 * self.half) ** 2 / 4.0


def uniform_points(n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 2) points uniform over the domain [-1, 1]²."""
    return rng.uniform(-1.0, 1.0, size=(n, 2))


def imbalanced_points(n: int, rng: np.random.Generator, square: Square, fraction: float = 0.5) -> np.ndarray:
    """(n, 2) points: round(fraction · n) uniform in `square`, the others uniform over [-1, 1]², shuffled."""
    if not 0.0 <= fraction <= 1.0:
        raise ConfigError(f"imbalance fraction must be in [0, 1], got {fraction}")
    k = round(fraction * n)
    dense = np.asarray(square.centre) + rng.uniform(-square.half, square.half, size=(k, 2))  # (k, 2)
    x = np.concatenate([dense, uniform_points(n - k, rng)])  # (n, 2)
    return x[rng.permutation(n)]


def surface_map(x: np.ndarray) -> np.ndarray:
    """The known X → Y map of Fig. 3: (n, 2) → (n, 3), y = (x1, x2, sin(π x1) cos(π x2))."""
    x = np.asarray(x, dtype=float)
    return np.column_stack([x[:, 0], x[:, 1], np.sin(np.pi * x[:, 0]) * np.cos(np.pi * x[:, 1])])


def uniform_prior(n: int, dim: int = 2) -> Tensor:
    """(n, dim) samples of the uniform prior on [-1, 1]^dim (torch's global generator)."""
    return torch.rand(n, dim) * 2.0 - 1.0


# ---------------------------------------------------------------- configuration
@dataclass
class SyntheticConfig:
    """Sizes and training budget of both synthetic experiments (validated; `quick()` for tests and demos)."""

    n_domain: int = 4000  # rows of each domain set
    n_glue: int = 10  # paired points (Fig. 3)
    n_test: int = 2500  # held-out x, uniform over the domain
    steps: int = 1500  # training steps of each shared-latent run (Fig. 3)
    fig2_steps: int = 1500  # training steps of each single-domain WAE (Fig. 2)
    glue_steps: int = 1000  # full-batch steps of the glue-only net
    batch_size: int = 128  # per domain
    width: int = 64
    blocks: int = 2
    discriminator_width: int = 64
    discriminator_blocks: int = 1
    beta: float = 1.0  # eq. 3 prior-matching weight
    lambda_consensus: float = 1.0  # eq. 4
    lambda_cross: float = 1.0  # eq. 5
    lr: float = 1e-3
    lr_discriminator: float = 2e-3  # 4× the project's default: at 5e-4 the codes fill the prior too slowly
    lr_final_fraction: float = 0.1
    imbalance_fraction: float = 0.5  # share of an imbalanced set inside its dense square
    dense_half: float = 0.3  # half side of the dense squares (0.3: each covers 9 % of the domain)
    dense_offset: float = 0.5  # dense square centres: X (and Fig. 2) at (+o, +o), Y over g of (−o, −o)
    ladpp_oversample: float = 4.0
    ladpp_beta: float = 100.0
    ladpp_bank: int = 256  # LA-DPP batches drawn once per sampler
    threads: int = 1

    def __post_init__(self) -> None:
        for name, lo, hi in (("n_domain", 16, 10_000_000), ("n_glue", 2, 100_000), ("n_test", 1, 10_000_000),
                             ("steps", 1, 10_000_000), ("fig2_steps", 1, 10_000_000), ("glue_steps", 1, 10_000_000),
                             ("batch_size", 2, 100_000), ("width", 4, 4096), ("blocks", 0, 32),
                             ("discriminator_width", 4, 4096), ("discriminator_blocks", 0, 32),
                             ("ladpp_bank", 1, 100_000), ("threads", 1, 256)):
            check_int(self, name, lo, hi)
        for name, lo, hi in (("beta", 0.0, 1e6), ("lambda_consensus", 0.0, 1e6), ("lambda_cross", 0.0, 1e6),
                             ("lr_final_fraction", 0.0, 1.0), ("imbalance_fraction", 0.0, 1.0),
                             ("ladpp_oversample", 1.0, 1e3)):
            check_float(self, name, lo, hi)
        for name in ("lr", "lr_discriminator", "ladpp_beta"):
            check_float(self, name, 0.0, 1e9 if name == "ladpp_beta" else 1.0, lo_open=True)
        if self.batch_size * self.ladpp_oversample > self.n_domain:
            raise ConfigError(f"SyntheticConfig: batch_size × ladpp_oversample = "
                              f"{self.batch_size * self.ladpp_oversample:g} exceeds n_domain = {self.n_domain}")
        check_float(self, "dense_half", 0.0, 1.0, lo_open=True)
        check_float(self, "dense_offset", 0.0, 1.0)
        if self.dense_offset + self.dense_half > 1.0:
            raise ConfigError(f"SyntheticConfig: dense_offset + dense_half = {self.dense_offset + self.dense_half:g} "
                              "puts the dense squares outside the domain [-1, 1]²; it must be <= 1")

    @property
    def x_dense(self) -> Square:
        """Where the imbalanced X set (and Fig. 2's imbalanced set) is dense."""
        return Square((self.dense_offset, self.dense_offset), self.dense_half)

    @property
    def y_dense(self) -> Square:
        """The x-preimage of where the imbalanced Y set is dense (y1, y2 = x1, x2)."""
        return Square((-self.dense_offset, -self.dense_offset), self.dense_half)

    @classmethod
    def quick(cls) -> SyntheticConfig:
        """A reduced run (a few seconds per model) that keeps the data sizes of the full one."""
        return cls(n_domain=2000, n_test=1500, steps=350, fig2_steps=300, glue_steps=500, ladpp_bank=64)

    def wae_config(self) -> WaeConfig:
        return WaeConfig(latent_dim=2, width=self.width, blocks=self.blocks,
                         discriminator_width=self.discriminator_width,
                         discriminator_blocks=self.discriminator_blocks, beta=self.beta,
                         lambda_consensus=self.lambda_consensus, lambda_cross=self.lambda_cross, lr=self.lr,
                         lr_discriminator=self.lr_discriminator, lr_final_fraction=self.lr_final_fraction)

    def to_dict(self) -> dict:
        return asdict(self)


# ---------------------------------------------------------------- mini-batches
class _Batches:
    """Uniform or LA-DPP mini-batches (as float32 tensors) of one (N, D) data set."""

    def __init__(self, data: np.ndarray, cfg: SyntheticConfig, ladpp: bool, rng: np.random.Generator, seed: int):
        self.data = torch.from_numpy(np.ascontiguousarray(data, dtype=np.float32))  # (N, D)
        self.batch_size, self.rng = cfg.batch_size, rng
        self.bank: np.ndarray | None = None
        if ladpp:
            sampler = LadppBatchSampler(data, cfg.batch_size, oversample=cfg.ladpp_oversample, beta=cfg.ladpp_beta,
                                        seed=seed)
            bank_rng = np.random.default_rng([seed, 3])
            self.bank = np.stack([sampler.batch(bank_rng) for _ in range(cfg.ladpp_bank)])  # (bank, B)

    def next(self) -> Tensor:
        if self.bank is None:
            idx = self.rng.choice(len(self.data), self.batch_size, replace=False)  # (B,)
        else:
            idx = self.bank[self.rng.integers(len(self.bank))]
        return self.data[torch.from_numpy(idx)]  # (B, D)


def _cosine(cfg: SyntheticConfig, fraction: float) -> float:
    f = cfg.lr_final_fraction
    return f + (1.0 - f) * 0.5 * (1.0 + math.cos(math.pi * min(1.0, fraction)))


def _set_lr(opt: torch.optim.Optimizer, lr: float) -> None:
    for group in opt.param_groups:
        group["lr"] = lr


class _Threads:
    """Fixed torch thread count and deterministic kernels inside the block."""

    def __init__(self, n: int):
        self.n = n

    def __enter__(self) -> None:
        self.prev = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
        torch.set_num_threads(self.n)
        torch.use_deterministic_algorithms(True)

    def __exit__(self, *exc) -> None:
        torch.set_num_threads(self.prev[0])
        torch.use_deterministic_algorithms(self.prev[1])


def _report(on_step: StepFn | None, phase: str, step: int, total: int) -> None:
    if on_step is not None and (step % 50 == 0 or step == total):
        on_step(phase, 50 if step % 50 == 0 else step % 50)


# ---------------------------------------------------------------- models and training
def train_single_wae(data: np.ndarray, cfg: SyntheticConfig, ladpp: bool, seed: int,
                     on_step: StepFn | None = None, phase: str = "wae") -> DomainWAE:
    """Fig. 2: a WAE (encoder, decoder, latent discriminator) on (N, 2) data with a uniform prior on [-1, 1]²."""
    wcfg = cfg.wae_config()
    with _Threads(cfg.threads):
        torch.manual_seed(seed)
        model = DomainWAE(data.shape[1], wcfg)
        gen = list(model.encoder.parameters()) + list(model.decoder.parameters())
        opt_g = torch.optim.Adam(gen, lr=cfg.lr, fused=True)
        opt_d = torch.optim.Adam(model.discriminator.parameters(), lr=cfg.lr_discriminator, fused=True)
        batches = _Batches(data, cfg, ladpp, np.random.default_rng([seed, 1]), seed)
        for step in range(1, cfg.fig2_steps + 1):
            scale = _cosine(cfg, (step - 1) / cfg.fig2_steps)
            _set_lr(opt_g, cfg.lr * scale)
            _set_lr(opt_d, cfg.lr_discriminator * scale)
            x = batches.next()  # (B, 2)
            z = model.encoder(x)  # (B, 2)
            loss = l1_reconstruction(x, model.decoder(z)) + cfg.beta * encoder_adversarial(
                model.discriminator(z).squeeze(-1))
            opt_g.zero_grad(set_to_none=True)
            loss.backward()
            opt_g.step()
            logits = model.discriminator(torch.cat([uniform_prior(len(z)), z.detach()])).squeeze(-1)  # (2B,)
            d_loss = discriminator_bce(logits[:len(z)], logits[len(z):])
            opt_d.zero_grad(set_to_none=True)  # also drops what the generator step left in d
            d_loss.backward()
            opt_d.step()
            _report(on_step, phase, step, cfg.fig2_steps)
        model.eval()
    return model


def train_shared_latent(xs: np.ndarray, ys: np.ndarray, glue_x: np.ndarray, glue_y: np.ndarray,
                        cfg: SyntheticConfig, ladpp: bool, seed: int, on_step: StepFn | None = None,
                        phase: str = "shared") -> SharedLatentWAE:
    """Fig. 3: the LWL² shared latent WAE (eq. 3–5) on domain sets xs (N, 2), ys (M, 3) and glue pairs (G, 2/3).

    X is the model's "human" domain and Y its "robot" domain; every step uses one domain batch per domain and
    all glue pairs; the discriminators see the uniform prior on [-1, 1]².
    """
    with _Threads(cfg.threads):
        torch.manual_seed(seed)
        model = SharedLatentWAE(xs.shape[1], ys.shape[1], cfg.wae_config())
        opt_g = torch.optim.Adam(model.generator_parameters(), lr=cfg.lr, fused=True)
        opt_d = torch.optim.Adam(model.discriminator_parameters(), lr=cfg.lr_discriminator, fused=True)
        rng = np.random.default_rng([seed, 1])
        bx = _Batches(xs, cfg, ladpp, rng, seed + 11)
        by = _Batches(ys, cfg, ladpp, rng, seed + 13)
        gx = torch.from_numpy(glue_x.astype(np.float32))  # (G, 2)
        gy = torch.from_numpy(glue_y.astype(np.float32))  # (G, 3)
        for step in range(1, cfg.steps + 1):
            scale = _cosine(cfg, (step - 1) / cfg.steps)
            _set_lr(opt_g, cfg.lr * scale)
            _set_lr(opt_d, cfg.lr_discriminator * scale)
            out = generator_loss(model, Batch(human=bx.next(), robot=by.next(), paired_human=gx, paired_robot=gy))
            opt_g.zero_grad(set_to_none=True)
            out.total.backward()
            opt_g.step()
            d_loss = torch.zeros(())
            for domain, z in out.codes.items():
                n = len(z)  # B + G codes against as many prior samples, in one pass of d
                logits = model.discriminator_logits(domain, torch.cat([uniform_prior(n), z.detach()]))  # (2n,)
                d_loss = d_loss + discriminator_bce(logits[:n], logits[n:])
            opt_d.zero_grad(set_to_none=True)
            d_loss.backward()
            opt_d.step()
            _report(on_step, phase, step, cfg.steps)
        model.eval()
    return model


def train_glue_only(glue_x: np.ndarray, glue_y: np.ndarray, cfg: SyntheticConfig, seed: int,
                    on_step: StepFn | None = None, phase: str = "glue only") -> nn.Module:
    """The baseline: a feed-forward ResNet MLP x (G, 2) → y (G, 3), as deep as Q_x then P_y, fit to the glue
    pairs alone (L1, full batch, Adam with the same schedule)."""
    with _Threads(cfg.threads):
        torch.manual_seed(seed)
        net = ResidualMLP(glue_x.shape[1], glue_y.shape[1], cfg.width, 2 * cfg.blocks + 1)
        opt = torch.optim.Adam(net.parameters(), lr=cfg.lr, fused=True)
        gx = torch.from_numpy(glue_x.astype(np.float32))
        gy = torch.from_numpy(glue_y.astype(np.float32))
        for step in range(1, cfg.glue_steps + 1):
            _set_lr(opt, cfg.lr * _cosine(cfg, (step - 1) / cfg.glue_steps))
            loss = l1_reconstruction(gy, net(gx))
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            _report(on_step, phase, step, cfg.glue_steps)
        net.eval()
    return net


@torch.no_grad()
def _np(fn: Callable[[Tensor], Tensor], x: np.ndarray) -> np.ndarray:
    return fn(torch.from_numpy(np.ascontiguousarray(x, dtype=np.float32))).double().numpy()


def transfer(model: nn.Module, x: np.ndarray) -> np.ndarray:
    """X → Y: (n, 2) → (n, 3); P_y(Q_x(x)) for a shared latent model, the net itself for the glue-only one."""
    if isinstance(model, SharedLatentWAE):
        return _np(lambda t: model.decode("robot", model.encode("human", t)), x)
    return _np(model, x)


# ---------------------------------------------------------------- Fig. 2
@dataclass
class Fig2Run:
    """One single-domain WAE: its codes, decoded prior grid and measures."""

    dataset: str  # "uniform" | "imbalanced"
    ladpp: bool
    square: Square  # the dense square of the imbalanced set
    data: np.ndarray  # (N, 2) training set
    codes: np.ndarray  # (N, 2) Q(x) of the training set
    decoded_grid: np.ndarray  # (G², 2) P(z) of a uniform grid over the prior square
    rec_err: float  # mean ‖x − P(Q(x))‖ on uniform test points
    rec_err_sparse: float  # the same, test points outside the dense square
    square_share_latent: float  # share of the prior grid that decodes into the dense square
    decoded_outside: float  # share of the prior grid that decodes outside the domain (by more than 0.05)
    latent_coverage: float  # share of the cells of a 10 × 10 grid over the prior square holding a code

    def summary(self) -> dict:
        return {"rec_err": self.rec_err, "rec_err_sparse": self.rec_err_sparse,
                "square_share_latent": self.square_share_latent, "decoded_outside": self.decoded_outside,
                "latent_coverage": self.latent_coverage}


def latent_coverage(codes: np.ndarray, cells: int = 10) -> float:
    """Share of the cells of a cells × cells grid over the prior square [-1, 1]² that hold one of the (n, 2) codes."""
    inside = codes[np.all(np.abs(codes) < 1.0, axis=1)]  # (m, 2)
    idx = np.floor((inside + 1.0) / 2.0 * cells).astype(int)  # (m, 2)
    return len(np.unique(idx[:, 0] * cells + idx[:, 1])) / cells**2


def prior_grid(n: int = 40) -> np.ndarray:
    """(n², 2) cell centres of an n × n grid over the prior square [-1, 1]²."""
    c = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    g1, g2 = np.meshgrid(c, c, indexing="ij")
    return np.column_stack([g1.ravel(), g2.ravel()])


FIG2_RUNS = (("uniform", False), ("uniform", True), ("imbalanced", False), ("imbalanced", True))


def fig2_run(cfg: SyntheticConfig, seed: int, dataset: str, ladpp: bool, on_step: StepFn | None = None) -> Fig2Run:
    """One WAE of Fig. 2 on the `dataset` ("uniform" | "imbalanced") set of `seed`, uniform or LA-DPP batches."""
    if dataset not in ("uniform", "imbalanced"):
        raise ConfigError(f"Fig. 2 data set must be 'uniform' or 'imbalanced', got {dataset!r}")
    rng = np.random.default_rng([seed, 2])
    sets = {"uniform": uniform_points(cfg.n_domain, rng),
            "imbalanced": imbalanced_points(cfg.n_domain, rng, cfg.x_dense, cfg.imbalance_fraction)}
    test = uniform_points(cfg.n_test, rng)  # (T, 2)
    data, square = sets[dataset], cfg.x_dense
    model = train_single_wae(data, cfg, ladpp, seed, on_step, f"Fig. 2 {dataset}{' LA-DPP' if ladpp else ''}")
    err = np.linalg.norm(_np(model.decoder, _np(model.encoder, test)) - test, axis=1)  # (T,)
    decoded = _np(model.decoder, prior_grid())  # (G², 2)
    codes = _np(model.encoder, data)  # (N, 2)
    return Fig2Run(dataset, ladpp, square, data, codes, decoded, float(err.mean()),
                   float(err[~square.contains(test)].mean()), float(square.contains(decoded).mean()),
                   float(np.any(np.abs(decoded) > 1.05, axis=1).mean()), latent_coverage(codes))


def run_fig2(cfg: SyntheticConfig, seed: int = 0, on_step: StepFn | None = None) -> list[Fig2Run]:
    """The four WAEs of Fig. 2: {uniform, imbalanced} data × {uniform, LA-DPP} batches."""
    return [fig2_run(cfg, seed, name, ladpp, on_step) for name, ladpp in FIG2_RUNS]


# ---------------------------------------------------------------- Fig. 3
@dataclass
class Fig3Data:
    """The sets of one Fig. 3 trial."""

    glue_x: np.ndarray  # (G, 2)
    glue_y: np.ndarray  # (G, 3)
    x_balanced: np.ndarray  # (N, 2)
    y_balanced: np.ndarray  # (N, 3) g of an independent uniform draw (unpaired with x_balanced)
    x_imbalanced: np.ndarray  # (N, 2) dense in x_square
    y_imbalanced: np.ndarray  # (N, 3) dense over g(y_square)
    test_x: np.ndarray  # (T, 2) uniform
    test_y: np.ndarray  # (T, 3) g(test_x)
    x_square: Square
    y_square: Square


def fig3_data(cfg: SyntheticConfig, seed: int) -> Fig3Data:
    rng = np.random.default_rng([seed, 3])
    glue_x = uniform_points(cfg.n_glue, rng)
    test_x = uniform_points(cfg.n_test, rng)
    f, n = cfg.imbalance_fraction, cfg.n_domain
    x_balanced = uniform_points(n, rng)
    y_balanced = surface_map(uniform_points(n, rng))  # an independent draw: the domain sets are unpaired
    x_imbalanced = imbalanced_points(n, rng, cfg.x_dense, f)
    y_imbalanced = surface_map(imbalanced_points(n, rng, cfg.y_dense, f))
    return Fig3Data(glue_x, surface_map(glue_x), x_balanced, y_balanced, x_imbalanced, y_imbalanced, test_x,
                    surface_map(test_x), cfg.x_dense, cfg.y_dense)


@dataclass
class Fig3Trial:
    """One seed of Fig. 3: the data, and per method the test-set predictions and mean transfer error."""

    seed: int
    data: Fig3Data
    predictions: dict[str, np.ndarray] = field(default_factory=dict)  # method → (T, 3)
    errors: dict[str, float] = field(default_factory=dict)  # method → mean ‖ŷ − y‖


def fig3_method(cfg: SyntheticConfig, seed: int, method: str, on_step: StepFn | None = None) -> np.ndarray:
    """Train one Fig. 3 method on the sets of `seed`: its (T, 3) predictions of the test set."""
    if method not in METHODS:
        raise ConfigError(f"Fig. 3 method must be one of {METHODS}, got {method!r}")
    d = fig3_data(cfg, seed)
    phase = f"Fig. 3 seed {seed}: {method.replace('_', ' ')}"
    if method == "glue_only":
        model = train_glue_only(d.glue_x, d.glue_y, cfg, seed, on_step, phase)
    else:
        xs, ys = (d.x_balanced, d.y_balanced) if method == "balanced" else (d.x_imbalanced, d.y_imbalanced)
        model = train_shared_latent(xs, ys, d.glue_x, d.glue_y, cfg, method == "imbalanced_ladpp", seed, on_step,
                                    phase)
    return transfer(model, d.test_x)


def fig3_trial(cfg: SyntheticConfig, seed: int, predictions: dict[str, np.ndarray]) -> Fig3Trial:
    """A trial from the predictions of each method (method → (T, 3)), scored on the test set of `seed`."""
    d = fig3_data(cfg, seed)
    trial = Fig3Trial(seed, d)
    for method in METHODS:
        trial.predictions[method] = predictions[method]
        trial.errors[method] = float(np.linalg.norm(predictions[method] - d.test_y, axis=1).mean())
    return trial


def run_fig3_trial(cfg: SyntheticConfig, seed: int, on_step: StepFn | None = None) -> Fig3Trial:
    """Train the four methods of Fig. 3 on the sets of `seed` and score them on its test set."""
    return fig3_trial(cfg, seed, {m: fig3_method(cfg, seed, m, on_step) for m in METHODS})


def total_steps(cfg: SyntheticConfig, n_seeds: int, fig2: bool = True) -> int:
    """Training steps of a whole run (for progress bars)."""
    return (len(FIG2_RUNS) * cfg.fig2_steps if fig2 else 0) + n_seeds * (3 * cfg.steps + cfg.glue_steps)


@dataclass
class SyntheticResult:
    fig2: list[Fig2Run]
    trials: list[Fig3Trial]
    seconds: float
    jobs: int  # worker processes used

    def mean_errors(self) -> dict[str, float]:
        return {m: float(np.mean([t.errors[m] for t in self.trials])) for m in METHODS}


Task = tuple  # ("fig2", seed, dataset, ladpp) | ("fig3", seed, method)


def _run_task(task: tuple[SyntheticConfig, Task], report: StepFn) -> Fig2Run | np.ndarray:
    cfg, t = task
    if t[0] == "fig2":
        return fig2_run(cfg, t[1], t[2], t[3], report)
    return fig3_method(cfg, t[1], t[2], report)


def run_synthetic(cfg: SyntheticConfig, seeds: list[int], on_step: StepFn | None = None, fig2: bool = True,
                  jobs: int = 1) -> SyntheticResult:
    """Fig. 2 (on the first seed) and Fig. 3 on every seed; `jobs` > 1 trains that many models at once in worker
    processes (each run is seeded on its own, so the results do not depend on `jobs`)."""
    if not seeds:
        raise ConfigError("at least one seed is needed")
    check_jobs(jobs)
    started = time.perf_counter()
    tasks: list[Task] = [("fig2", seeds[0], name, ladpp) for name, ladpp in FIG2_RUNS] if fig2 else []
    tasks += [("fig3", s, m) for s in seeds for m in ("balanced", "imbalanced", "imbalanced_ladpp", "glue_only")]
    jobs = min(jobs, len(tasks))
    results = run_tasks(_run_task, [(cfg, t) for t in tasks], jobs, on_step)
    done = dict(zip(tasks, results))
    runs = [done[t] for t in tasks if t[0] == "fig2"]
    trials = [fig3_trial(cfg, s, {m: done[("fig3", s, m)] for m in METHODS}) for s in seeds]
    return SyntheticResult(runs, trials, time.perf_counter() - started, jobs)
