"""The ALE baseline (Yin et al., "Associate latent encodings in learning from demonstrations", AAAI 2017):
two VAEs, human and robot, whose latent spaces are associated on the glue pairs.

Each encoder outputs the mean and log-variance of a Gaussian q(z|x); training decodes a reparameterised
sample z = μ + σ ε and penalises KL(q(z|x) ‖ N(0, I)) (weighted by `beta`); the association uses the same
latent consensus (on the means) and cross-domain reconstruction losses as LWL². The deterministic code used
at run time (and exported) is the mean μ. Same ResNet MLPs, same trainer, same data.
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from .config import AleConfig
from .wae import DOMAINS, Encoded, ResidualMLP, check_domain


class GaussianEncoder(nn.Module):
    """x (B, dim) → (μ (B, z), log σ² (B, z)); log σ² is clamped to [−12, 8] for numerical safety."""

    def __init__(self, dim: int, cfg: AleConfig):
        super().__init__()
        self.latent_dim = cfg.latent_dim
        self.net = ResidualMLP(dim, 2 * cfg.latent_dim, cfg.width, cfg.blocks)

    def forward(self, x: Tensor) -> tuple[Tensor, Tensor]:
        out = self.net(x)  # (B, 2z)
        return out[:, :self.latent_dim], out[:, self.latent_dim:].clamp(-12.0, 8.0)


class MeanEncoder(nn.Module):
    """The exported deterministic encoder: x (B, dim) → μ (B, z)."""

    def __init__(self, encoder: GaussianEncoder):
        super().__init__()
        self.encoder = encoder

    def forward(self, x: Tensor) -> Tensor:
        return self.encoder(x)[0]


class DomainVAE(nn.Module):
    def __init__(self, dim: int, cfg: AleConfig):
        super().__init__()
        self.encoder = GaussianEncoder(dim, cfg)
        self.decoder = ResidualMLP(cfg.latent_dim, dim, cfg.width, cfg.blocks)


class SharedLatentVAE(nn.Module):
    """Two VAEs on one associated latent space; the interface of `SharedLatentWAE`, without discriminators."""

    method = "ale"

    def __init__(self, human_dim: int, robot_dim: int, cfg: AleConfig):
        super().__init__()
        self.config = cfg
        self.dims = {"human": int(human_dim), "robot": int(robot_dim)}
        self.domains = nn.ModuleDict({d: DomainVAE(self.dims[d], cfg) for d in DOMAINS})

    @property
    def latent_dim(self) -> int:
        return self.config.latent_dim

    def encode(self, domain: str, x: Tensor) -> Tensor:
        """(B, dim) z-scored → (B, z) the posterior mean."""
        return self.domains[check_domain(domain)].encoder(x)[0]

    def decode(self, domain: str, z: Tensor) -> Tensor:
        return self.domains[check_domain(domain)].decoder(z)

    def encode_train(self, domain: str, x: Tensor) -> Encoded:
        """A reparameterised sample, the mean, and the KL term (mean over the batch of Σ over z)."""
        from .losses import gaussian_kl

        mu, logvar = self.domains[check_domain(domain)].encoder(x)  # (B, z) each
        z = mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)  # (B, z)
        return Encoded(z, mu, gaussian_kl(mu, logvar))

    def has_discriminator(self) -> bool:
        return False

    def discriminator_logits(self, domain: str, z: Tensor) -> Tensor:
        raise NotImplementedError("the ALE baseline has no discriminator")

    def generator_parameters(self) -> list[nn.Parameter]:
        return list(self.parameters())

    def discriminator_parameters(self) -> list[nn.Parameter]:
        return []

    def export_encoder(self, domain: str) -> nn.Module:
        return MeanEncoder(self.domains[check_domain(domain)].encoder)

    def export_decoder(self, domain: str) -> nn.Module:
        return self.domains[check_domain(domain)].decoder

