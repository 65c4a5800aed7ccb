"""The LWL² networks (paper §IV-B): per domain a Wasserstein auto-encoder, an encoder Q, a decoder P and a
latent discriminator d, all ResNet MLPs with tanh; the two domains share one latent space.

Domains are "human" (15-D z-scored pose features) and "robot" (n z-scored joint angles). Every model of this
package (`SharedLatentWAE` here, `SharedLatentVAE` in ale.py) offers the same interface to the trainer:
`encode_train`, `encode`, `decode`, `discriminator_logits` and the parameter groups.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor, nn

from lwl2_ros.core.errors import ConfigError

from .config import WaeConfig

DOMAINS = ("human", "robot")


def check_domain(domain: str) -> str:
    if domain not in DOMAINS:
        raise ConfigError(f"domain must be one of {DOMAINS}, got {domain!r}")
    return domain


class ResidualMLP(nn.Module):
    """x (B, in) → tanh(W_in x) → `blocks` × [h + tanh(W h + b)] → W_out h (B, out): linear output."""

    def __init__(self, in_dim: int, out_dim: int, width: int, blocks: int):
        super().__init__()
        self.inp = nn.Linear(in_dim, width)
        self.blocks = nn.ModuleList(nn.Linear(width, width) for _ in range(blocks))
        self.out = nn.Linear(width, out_dim)

    def forward(self, x: Tensor) -> Tensor:
        h = torch.tanh(self.inp(x))  # (B, width)
        for layer in self.blocks:
            h = h + torch.tanh(layer(h))  # (B, width) residual block x + f(x)
        return self.out(h)  # (B, out)


@dataclass
class Encoded:
    """What encoding a training batch gives the losses."""

    z: Tensor  # (B, z) the code decoded in training (a sample for a VAE)
    code: Tensor  # (B, z) the deterministic code, used for consensus (= z for a WAE, the mean for a VAE)
    penalty: Tensor  # () prior-matching term of the encoder (WAE: adversarial; VAE: KL), not yet weighted


class DomainWAE(nn.Module):
    """Encoder Q: x → z, decoder P: z → x and latent discriminator d: z → logit (prior vs. encoded)."""

    def __init__(self, dim: int, cfg: WaeConfig):
        super().__init__()
        self.encoder = ResidualMLP(dim, cfg.latent_dim, cfg.width, cfg.blocks)
        self.decoder = ResidualMLP(cfg.latent_dim, dim, cfg.width, cfg.blocks)
        self.discriminator = ResidualMLP(cfg.latent_dim, 1, cfg.discriminator_width, cfg.discriminator_blocks)


class SharedLatentWAE(nn.Module):
    """Two WAEs, human and robot, on one latent space (trained with eq. 3–5, see losses.py)."""

    method = "lwl2"

    def __init__(self, human_dim: int, robot_dim: int, cfg: WaeConfig):
        super().__init__()
        self.config = cfg
        self.dims = {"human": int(human_dim), "robot": int(robot_dim)}
        self.domains = nn.ModuleDict({d: DomainWAE(self.dims[d], cfg) for d in DOMAINS})

    @property
    def latent_dim(self) -> int:
        return self.config.latent_dim

    def encode(self, domain: str, x: Tensor) -> Tensor:
        """(B, dim) z-scored → (B, z) deterministic code."""
        return self.domains[check_domain(domain)].encoder(x)

    def decode(self, domain: str, z: Tensor) -> Tensor:
        """(B, z) → (B, dim) z-scored reconstruction."""
        return self.domains[check_domain(domain)].decoder(z)

    def discriminator_logits(self, domain: str, z: Tensor) -> Tensor:
        """(B, z) → (B,) logits of "drawn from the prior" (WAE-GAN discriminator)."""
        return self.domains[check_domain(domain)].discriminator(z).squeeze(-1)

    def encode_train(self, domain: str, x: Tensor) -> Encoded:
        """Codes of a training batch and the encoder's adversarial term −E log σ(d(Q(x))) (fool d)."""
        from .losses import encoder_adversarial

        z = self.encode(domain, x)  # (B, z)
        return Encoded(z, z, encoder_adversarial(self.discriminator_logits(domain, z)))

    def has_discriminator(self) -> bool:
        return True

    def generator_parameters(self) -> list[nn.Parameter]:
        return [p for d in self.domains.values() for m in (d.encoder, d.decoder) for p in m.parameters()]

    def discriminator_parameters(self) -> list[nn.Parameter]:
        return [p for d in self.domains.values() for p in d.discriminator.parameters()]

    def export_encoder(self, domain: str) -> nn.Module:
        """A module x (B, dim) z-scored → z (B, z), for ONNX export."""
        return self.domains[check_domain(domain)].encoder

    def export_decoder(self, domain: str) -> nn.Module:
        """A module z (B, z) → x (B, dim) z-scored, for ONNX export."""
        return self.domains[check_domain(domain)].decoder


def build_model(human_dim: int, robot_dim: int, cfg: WaeConfig) -> nn.Module:
    """SharedLatentWAE for a WaeConfig, the ALE baseline's SharedLatentVAE for an AleConfig."""
    from .ale import SharedLatentVAE
    from .config import AleConfig

    if isinstance(cfg, AleConfig):
        return SharedLatentVAE(human_dim, robot_dim, cfg)
    return SharedLatentWAE(human_dim, robot_dim, cfg)
