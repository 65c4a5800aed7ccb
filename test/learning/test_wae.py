"""Networks, configs and loss terms of the shared latent models, on hand-computed tiny cases."""

from __future__ import annotations

import math

import pytest
import torch

from lwl2_ros.core.errors import ConfigError
from lwl2_ros.learning.config import AleConfig, TrainConfig, WaeConfig, model_config_for, model_config_from_dict
from lwl2_ros.learning.losses import (
    Batch,
    cross_reconstruction,
    discriminator_bce,
    discriminator_loss,
    encoder_adversarial,
    gaussian_kl,
    generator_loss,
    l1_reconstruction,
    latent_consensus,
)
from lwl2_ros.learning.wae import ResidualMLP, SharedLatentWAE, build_model


def test_residual_mlp_shapes_and_formula():
    torch.manual_seed(0)
    net = ResidualMLP(15, 4, width=16, blocks=2)
    x = torch.randn(7, 15)
    y = net(x)
    assert y.shape == (7, 4)
    assert len(net.blocks) == 2 and net.inp.out_features == 16
    h = torch.tanh(x @ net.inp.weight.T + net.inp.bias)
    for layer in net.blocks:
        h = h + torch.tanh(h @ layer.weight.T + layer.bias)  # residual x + f(x)
    assert torch.allclose(y, h @ net.out.weight.T + net.out.bias, atol=1e-6)
    with torch.no_grad():  # zero residual branches: the blocks are the identity
        for layer in net.blocks:
            layer.weight.zero_()
            layer.bias.zero_()
    assert torch.allclose(net(x), net.out(torch.tanh(net.inp(x))), atol=1e-6)


@pytest.mark.parametrize("cfg", [WaeConfig(latent_dim=3, width=8, blocks=1, discriminator_width=8),
                                 AleConfig(latent_dim=3, width=8, blocks=1)])
def test_shared_latent_model_shapes(cfg):
    torch.manual_seed(0)
    model = build_model(15, 13, cfg)
    assert model.method == cfg.method and model.dims == {"human": 15, "robot": 13}
    xh, xr = torch.randn(5, 15), torch.randn(5, 13)
    assert model.encode("human", xh).shape == (5, 3)
    assert model.decode("robot", model.encode("human", xh)).shape == (5, 13)
    assert model.decode("human", model.encode("robot", xr)).shape == (5, 15)
    enc = model.encode_train("robot", xr)
    assert enc.z.shape == enc.code.shape == (5, 3) and enc.penalty.shape == ()
    assert torch.equal(enc.code, model.encode("robot", xr))
    if model.method == "lwl2":
        assert model.discriminator_logits("human", enc.z).shape == (5,)
        assert torch.equal(enc.z, enc.code)  # deterministic encoder
        assert len(model.discriminator_parameters()) > 0
    else:
        assert not torch.equal(enc.z, enc.code)  # reparameterised sample ≠ mean
        assert model.discriminator_parameters() == []
    with pytest.raises(ConfigError, match="domain must be one of"):
        model.encode("cat", xh)


def test_l1_consensus_and_cross_by_hand():
    x = torch.tensor([[1.0, 2.0], [3.0, 4.0]])
    x_hat = torch.tensor([[0.0, 0.0], [3.0, 6.0]])
    assert l1_reconstruction(x, x_hat).item() == pytest.approx((3 + 2) / 2)  # per-row L1 sums, batch mean
    z_h = torch.tensor([[3.0, 4.0], [1.0, 1.0]])
    z_r = torch.tensor([[0.0, 0.0], [1.0, 1.0]])
    assert latent_consensus(z_h, z_r).item() == pytest.approx((5 + 0) / 2)  # Euclidean, not squared
    r_from_h = torch.tensor([[0.5, 0.5, 0.5]])
    x_r = torch.tensor([[0.0, 0.0, 0.0]])
    h_from_r = torch.tensor([[1.0, -1.0]])
    x_h = torch.tensor([[0.0, 0.0]])
    assert cross_reconstruction(r_from_h, x_r, h_from_r, x_h).item() == pytest.approx(1.5 + 2.0)


def test_discriminator_bce_and_adversarial_with_known_logits():
    zero = torch.zeros(4)
    assert discriminator_bce(zero, zero).item() == pytest.approx(2 * math.log(2))  # chance level
    lp = torch.tensor([math.log(3.0)])  # σ = 3/4 for a prior sample (label 1): −log 3/4
    le = torch.tensor([math.log(3.0)])  # σ = 3/4 for a code (label 0): −log 1/4
    assert discriminator_bce(lp, le).item() == pytest.approx(math.log(4 / 3) + math.log(4))
    assert discriminator_bce(torch.tensor([30.0]), torch.tensor([-30.0])).item() < 1e-12
    assert encoder_adversarial(zero).item() == pytest.approx(math.log(2))
    assert encoder_adversarial(torch.tensor([math.log(3.0)])).item() == pytest.approx(math.log(4 / 3))


def test_gaussian_kl_by_hand():
    mu = torch.tensor([[1.0, 0.0]])
    logvar = torch.tensor([[0.0, math.log(2.0)]])
    want = 0.5 * (1 + 1 - 1 - 0) + 0.5 * (0 + 2 - 1 - math.log(2))
    assert gaussian_kl(mu, logvar).item() == pytest.approx(want)
    assert gaussian_kl(torch.zeros(3, 2), torch.zeros(3, 2)).item() == 0.0


def test_generator_total_is_the_weighted_sum_and_uses_the_pairs():
    torch.manual_seed(0)
    cfg = WaeConfig(latent_dim=2, width=8, blocks=1, discriminator_width=8, beta=0.5, lambda_consensus=2.0,
                    lambda_cross=3.0)
    model = SharedLatentWAE(15, 13, cfg)
    batch = Batch(torch.randn(6, 15), torch.randn(5, 13), torch.randn(3, 15), torch.randn(3, 13))
    out = generator_loss(model, batch)
    t = {k: v.item() for k, v in out.terms.items()}
    want = (t["rec_human"] + t["rec_robot"] + 0.5 * (t["prior_human"] + t["prior_robot"]) + 2.0 * t["consensus"]
            + 3.0 * t["cross"])
    assert out.total.item() == pytest.approx(want, rel=1e-6)
    with torch.no_grad():
        zh, zr = model.encode("human", batch.paired_human), model.encode("robot", batch.paired_robot)
        assert t["consensus"] == pytest.approx(torch.linalg.vector_norm(zh - zr, dim=1).mean().item(), rel=1e-5)
        cross = (l1_reconstruction(batch.paired_robot, model.decode("robot", zh))
                 + l1_reconstruction(batch.paired_human, model.decode("human", zr)))
        assert t["cross"] == pytest.approx(cross.item(), rel=1e-5)
        xr = torch.cat([batch.robot, batch.paired_robot])
        assert t["rec_robot"] == pytest.approx(l1_reconstruction(xr, model.decode("robot", model.encode("robot", xr)))
                                               .item(), rel=1e-5)
    assert out.codes["human"].shape == (9, 2) and out.codes["robot"].shape == (8, 2)
    d = discriminator_loss(model, out.codes)
    assert d.item() > 0 and d.requires_grad


def test_configs_validate_and_round_trip():
    for bad, field in [({"latent_dim": 0}, "latent_dim"), ({"width": 2.5}, "width"), ({"beta": -1.0}, "beta"),
                       ({"lr": 0.0}, "lr"), ({"lambda_cross": float("nan")}, "lambda_cross")]:
        with pytest.raises(ConfigError, match=rf"WaeConfig\.{field} must be"):
            WaeConfig(**bad)
    for bad, field in [({"steps": 0}, "steps"), ({"batch_size": 1}, "batch_size"), ({"minutes": 0.0}, "minutes"),
                       ({"ladpp": "yes"}, "ladpp"), ({"ladpp_robot_features": "elbows"}, "ladpp_robot_features"),
                       ({"holdout_fraction": 0.95}, "holdout_fraction"), ({"threads": 0}, "threads")]:
        with pytest.raises(ConfigError, match=rf"TrainConfig\.{field} must be"):
            TrainConfig(**bad)
    ale = AleConfig(latent_dim=3)
    assert model_config_from_dict(ale.to_dict()) == ale and isinstance(model_config_from_dict(ale.to_dict()), AleConfig)
    assert model_config_from_dict(WaeConfig().to_dict()) == WaeConfig()
    assert TrainConfig.from_dict(TrainConfig(steps=5, minutes=1.5).to_dict()) == TrainConfig(steps=5, minutes=1.5)
    with pytest.raises(ConfigError, match="unknown fields"):
        TrainConfig.from_dict({"stepz": 3})
    with pytest.raises(ConfigError, match="method must be one of"):
        model_config_for("vae")
