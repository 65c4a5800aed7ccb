"""The training losses of LWL² (paper §IV-B, eq. 3–5) and of the ALE baseline.

With x_h human features and x_r robot joint angles (both z-scored), per-sample costs averaged over the batch:

  rec_d     = E ‖x_d − P_d(Q_d(x_d))‖₁                              eq. 3 reconstruction (L1, summed over dims)
  adv_d     = E softplus(−d_d(Q_d(x_d)))  = −E log σ(d_d(z))        eq. 3 prior matching, encoder side (WAE-GAN,
                                                                     non-saturating: the encoder fools d)
  disc_d    = E softplus(−d_d(z̃)) + E softplus(d_d(Q_d(x_d)))       discriminator BCE, z̃ ~ N(0, I) labelled 1,
                                                                     codes labelled 0; at its optimum this is
                                                                     log 4 − 2 JS(N(0, I) ‖ q(z))
  kl_d      = E ½ Σ_j (μ_j² + σ_j² − 1 − log σ_j²)                   ALE: KL(q(z|x) ‖ N(0, I)) instead of adv_d
  consensus = E ‖Q_h(x_h) − Q_r(x_r)‖₂  over glue pairs             eq. 4, Euclidean norm (not squared): the
                                                                     k-NN metric of the run-time lookup
  cross     = E ‖x_r − P_r(Q_h(x_h))‖₁ + E ‖x_h − P_h(Q_r(x_r))‖₁   eq. 5, over glue pairs

  generator total = Σ_d rec_d + β Σ_d (adv_d | kl_d) + λ_c consensus + λ_x cross

Reconstruction and prior terms use every row of a step (domain batch + glue batch of that domain).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from .wae import DOMAINS, Encoded


def l1_reconstruction(x: Tensor, x_hat: Tensor) -> Tensor:
    """E ‖x − x̂‖₁: (B, D), (B, D) → (); L1 summed over the D components, mean over the batch."""
    return (x - x_hat).abs().sum(dim=-1).mean()


def latent_consensus(z_h: Tensor, z_r: Tensor) -> Tensor:
    """Eq. 4: E ‖z_h − z_r‖₂ over glue pairs, (B, z), (B, z) → ()."""
    return torch.linalg.vector_norm(z_h - z_r, dim=-1).mean()


def cross_reconstruction(r_from_h: Tensor, x_r: Tensor, h_from_r: Tensor, x_h: Tensor) -> Tensor:
    """Eq. 5: E ‖x_r − P_r(Q_h(x_h))‖₁ + E ‖x_h − P_h(Q_r(x_r))‖₁."""
    return l1_reconstruction(x_r, r_from_h) + l1_reconstruction(x_h, h_from_r)


def discriminator_bce(logits_prior: Tensor, logits_encoded: Tensor) -> Tensor:
    """BCE of the latent discriminator: prior samples are class 1, encoded codes class 0; (B,), (B,) → ()."""
    return F.softplus(-logits_prior).mean() + F.softplus(logits_encoded).mean()


def encoder_adversarial(logits_encoded: Tensor) -> Tensor:
    """The encoder's side of the JS prior matching, non-saturating: −E log σ(d(Q(x))); (B,) → ()."""
    return F.softplus(-logits_encoded).mean()


def gaussian_kl(mu: Tensor, logvar: Tensor) -> Tensor:
    """KL(N(μ, σ²) ‖ N(0, I)) summed over z, mean over the batch; (B, z), (B, z) → ()."""
    return (0.5 * (mu.square() + logvar.exp() - 1.0 - logvar)).sum(dim=-1).mean()


@dataclass
class Batch:
    """One training step's data, z-scored float32: domain batches and a glue batch (rows paired)."""

    human: Tensor  # (B_h, 15)
    robot: Tensor  # (B_r, n)
    paired_human: Tensor  # (B_p, 15)
    paired_robot: Tensor  # (B_p, n)


@dataclass
class GeneratorLoss:
    total: Tensor  # () the weighted sum that is minimised
    terms: dict[str, Tensor]  # rec_human, rec_robot, prior_human, prior_robot, consensus, cross (unweighted)
    codes: dict[str, Tensor]  # domain → (B_d + B_p, z) codes decoded in training, for the discriminator step


def generator_loss(model: nn.Module, batch: Batch) -> GeneratorLoss:
    """Encoders and decoders of both domains: the generator total of the module docstring."""
    cfg = model.config
    n_pairs = batch.paired_human.shape[0]
    data = {"human": torch.cat([batch.human, batch.paired_human]),  # (B_h + B_p, 15)
            "robot": torch.cat([batch.robot, batch.paired_robot])}  # (B_r + B_p, n)
    enc: dict[str, Encoded] = {d: model.encode_train(d, data[d]) for d in DOMAINS}
    terms: dict[str, Tensor] = {}
    for d in DOMAINS:
        terms[f"rec_{d}"] = l1_reconstruction(data[d], model.decode(d, enc[d].z))
        terms[f"prior_{d}"] = enc[d].penalty
    terms["consensus"] = latent_consensus(enc["human"].code[-n_pairs:], enc["robot"].code[-n_pairs:])
    terms["cross"] = cross_reconstruction(model.decode("robot", enc["human"].z[-n_pairs:]), batch.paired_robot,
                                          model.decode("human", enc["robot"].z[-n_pairs:]), batch.paired_human)
    total = (terms["rec_human"] + terms["rec_robot"] + cfg.beta * (terms["prior_human"] + terms["prior_robot"])
             + cfg.lambda_consensus * terms["consensus"] + cfg.lambda_cross * terms["cross"])
    return GeneratorLoss(total, terms, {d: enc[d].z for d in DOMAINS})


def discriminator_loss(model: nn.Module, codes: dict[str, Tensor]) -> Tensor:
    """Σ_d discriminator BCE of d_d on N(0, I) samples against the (detached) codes of domain d."""
    total = torch.zeros(())
    for d in DOMAINS:
        z = codes[d].detach()  # (B, z)
        prior = torch.randn_like(z)  # (B, z) z̃ ~ N(0, I)
        total = total + discriminator_bce(model.discriminator_logits(d, prior), model.discriminator_logits(d, z))
    return total
