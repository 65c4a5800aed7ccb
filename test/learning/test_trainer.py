"""The trainer on a tiny real dataset: it learns, it is deterministic, LA-DPP batches are used, budgets and
early stopping end a run, and an interrupted run keeps its last good checkpoint."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lwl2_ros.core.data.ladpp import min_pairwise_distance, zscore
from lwl2_ros.io.dataset_build import BuildSettings, build_dataset
from lwl2_ros.io.dataset_store import DatasetStore
from lwl2_ros.learning.checkpoint import load_checkpoint
from lwl2_ros.learning.config import TrainConfig, WaeConfig
from lwl2_ros.learning.data import LadppBatches, MixedBatches, RandomBatches, TrainData, robot_ladpp_features
from lwl2_ros.learning.trainer import Trainer

TINY = WaeConfig(latent_dim=4, width=32, blocks=1, discriminator_width=16, lr=3e-3)


@pytest.fixture(scope="module")
def data(tmp_path_factory) -> TrainData:
    root = tmp_path_factory.mktemp("store")
    build_dataset(BuildSettings(n_robot=300, n_human_model=200, clips=["walk"]), root, log=lambda s: None)
    return TrainData.from_store(DatasetStore(root, "theo"))


def tiny_train(**kw) -> TrainConfig:
    base = {"steps": 40, "batch_size": 32, "paired_batch_size": 16, "eval_every": 10, "patience": 0,
            "checkpoint_every": 1000, "threads": 1, "ladpp": False}
    return TrainConfig(**(base | kw))


def test_overfits_a_tiny_set(data):
    cfg = tiny_train(steps=400, eval_every=400, holdout_fraction=0.0, domain_holdout=0, batch_size=64)
    trainer = Trainer(data, TINY, cfg)
    assert trainer.evaluator.glue_val_from_train  # nothing held out: the errors are training errors
    before = trainer.evaluator.quick(trainer.model)
    result = trainer.fit()
    after = trainer.evaluator.quick(result.model)
    assert result.steps == 400 and result.stopped_by == "steps"
    assert after["cross_rad"] < 0.5 * before["cross_rad"]
    assert after["rec_robot_rad"] < 0.6 * before["rec_robot_rad"]
    assert after["consensus"] < before["consensus"]
    assert after["rec_human_deg"] < before["rec_human_deg"]


def test_same_seed_same_weights_other_seed_other_weights(data):
    cfg = tiny_train(steps=15, ladpp=True)
    a = Trainer(data, TINY, cfg).fit().model.state_dict()
    b = Trainer(data, TINY, cfg).fit().model.state_dict()
    c = Trainer(data, TINY, tiny_train(steps=15, ladpp=True, seed=1)).fit().model.state_dict()
    assert a.keys() == b.keys()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a)


def test_ladpp_batches_are_used_and_spread_out(data):
    trainer = Trainer(data, TINY, tiny_train(steps=5, ladpp=True))
    assert isinstance(trainer.samplers["robot"], LadppBatches) and isinstance(trainer.samplers["human"], LadppBatches)
    assert isinstance(trainer.samplers["paired"], MixedBatches)  # glue batches stay uniform (clip + model pairs)
    trainer.fit()
    assert trainer.samplers["robot"].calls == 5 and trainer.samplers["human"].calls == 5
    # an LA-DPP batch is more spread out (on the eq. 14 hand features) than a uniform one of the same size
    rows = trainer.splits.robot_train
    feats = zscore(robot_ladpp_features(data, np.arange(len(data.robot_q)), "hands"))
    rng = np.random.default_rng(5)
    ladpp = [min_pairwise_distance(feats[trainer.samplers["robot"].batch(rng)]) for _ in range(8)]
    uniform = [min_pairwise_distance(feats[RandomBatches(rows, 32).batch(rng)]) for _ in range(8)]
    assert np.mean(ladpp) > 1.5 * np.mean(uniform)
    plain = Trainer(data, TINY, tiny_train(steps=5, ladpp=False))
    assert isinstance(plain.samplers["robot"], RandomBatches)


def test_interrupted_run_keeps_last_good_checkpoint(data, tmp_path):
    path = tmp_path / "ckpt.pt"
    trainer = Trainer(data, TINY, tiny_train(steps=100, checkpoint_every=10), checkpoint_path=path)
    saved = {}

    def stop(tr, step, logs):
        if step == 20:
            saved["w"] = {k: v.clone() for k, v in tr.model.state_dict().items()}
        if step == 25:
            raise KeyboardInterrupt("stopped by the test")

    with pytest.raises(KeyboardInterrupt):
        trainer.fit(callback=stop)
    assert trainer.last_checkpoint_step == 20
    assert not list(tmp_path.glob(".*.tmp"))
    ckpt = load_checkpoint(path, robot="theo", joint_names=data.joint_names)
    assert ckpt.step == 20 and ckpt.method == "lwl2" and ckpt.statistics.keys() == {"human_features", "robot_q"}
    model = ckpt.build_model()
    assert all(torch.equal(model.state_dict()[k], saved["w"][k]) for k in saved["w"])
    assert "optimizer_gen" in ckpt.state_dicts and "optimizer_disc" in ckpt.state_dicts
    assert torch.get_num_threads() >= 1 and not torch.are_deterministic_algorithms_enabled()  # settings restored


def test_time_budget_and_early_stopping(data, tmp_path):
    timed = Trainer(data, TINY, tiny_train(steps=10**6, minutes=0.02)).fit()
    assert timed.stopped_by == "minutes" and 0 < timed.steps < 10**6 and timed.seconds < 10
    early = Trainer(data, TINY, tiny_train(steps=2000, eval_every=1, patience=2), checkpoint_path=tmp_path / "c.pt")
    result = early.fit()
    assert result.stopped_by == "early_stopping" and result.steps < 2000
    best = min(h["cross_rad"] for h in result.history)
    assert result.checkpoint.metrics["best_cross_rad"] == pytest.approx(best)
    assert early.evaluator.quick(result.model)["cross_rad"] == pytest.approx(best)  # the best weights are kept
    assert load_checkpoint(tmp_path / "c.pt").step == result.steps
