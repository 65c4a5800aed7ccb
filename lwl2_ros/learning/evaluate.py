"""Held-out errors of a shared-latent model: reconstruction per domain and cross-domain transfer.

  rec_robot_rad   mean |q − P_r(Q_r(q))| over joints, held-out robot domain poses [rad]
  rec_human_deg   mean angle between the 5 bone directions and their reconstructions, held-out mocap rows [deg]
  cross_rad       mocap → robot on held-out glue pairs: mean |q − P_r(Q_h(x_h))| [rad]
  cross_hand_mm   the same poses through FK: mean distance of both hands to the paired pose's hands [mm]
  cross_human_deg robot → mocap on held-out glue pairs: bone direction error of P_h(Q_r(q)) [deg]
  consensus       mean ‖Q_h(x_h) − Q_r(x_r)‖₂ on held-out glue pairs (latent units)
  knn1_rad, knn1_hand_mm  the LWL² table look-up (k = 1): the bank pose whose code is nearest to Q_h(x_h)

Decoded poses are clipped to the joint limits before joint and FK errors (as a run-time consumer would).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from .data import Splits, TrainData

HAND_ROWS = (2, 5)  # r_hand, l_hand in RobotKinematics.joi_positions_many


@torch.no_grad()
def _apply(model: nn.Module, fn: str, domain: str, x: np.ndarray, chunk: int = 8192) -> np.ndarray:
    out = [getattr(model, fn)(domain, torch.from_numpy(np.ascontiguousarray(x[i:i + chunk], dtype=np.float32)))
           for i in range(0, len(x), chunk)]
    return torch.cat(out).numpy() if out else np.zeros((0, 0), np.float32)


def encode(model: nn.Module, domain: str, x_z: np.ndarray) -> np.ndarray:
    """(B, dim) z-scored → (B, z) deterministic codes."""
    return _apply(model, "encode", domain, x_z)


def decode(model: nn.Module, domain: str, z: np.ndarray) -> np.ndarray:
    """(B, z) → (B, dim) z-scored."""
    return _apply(model, "decode", domain, z)


def bone_angle_deg(x: np.ndarray, x_hat: np.ndarray) -> float:
    """Mean angle between the 5 unit bone vectors of (B, 15) features and of their reconstructions."""
    a = x.reshape(-1, 5, 3)
    b = x_hat.reshape(-1, 5, 3)
    cos = (a * b).sum(-1) / np.maximum(np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1), 1e-12)
    return float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))).mean())


class Evaluator:
    """Held-out arrays prepared once; `quick` during training, `full` at the end (FK and the k = 1 look-up)."""

    def __init__(self, data: TrainData, splits: Splits):
        self.data = data
        val = splits.paired_val if len(splits.paired_val) else splits.paired_train
        self.glue_val_from_train = len(splits.paired_val) == 0
        self.glue_h = data.paired_human[val]  # (V, 15) raw
        self.glue_q = data.paired_robot[val]  # (V, n) raw
        self.glue_train_h = data.paired_human[splits.paired_train]
        self.glue_train_q = data.paired_robot[splits.paired_train]
        rv = splits.robot_val if len(splits.robot_val) else splits.robot_train[:2000]
        hv = splits.human_val if len(splits.human_val) else splits.human_train[:2000]
        self.robot_q = data.robot_q[rv]  # (R, n)
        self.human = data.human[hv]  # (H, 15)

    def _robot_out(self, zq: np.ndarray) -> np.ndarray:
        return self.data.stats["robot_q"].invert(zq)

    def _human_out(self, zh: np.ndarray) -> np.ndarray:
        return self.data.stats["human_features"].invert(zh)

    def _cross(self, model: nn.Module, h: np.ndarray) -> np.ndarray:
        return self._robot_out(decode(model, "robot", encode(model, "human", self.data.z_human(h))))

    def quick(self, model: nn.Module) -> dict[str, float]:
        """cross_rad (the early-stopping metric), rec_robot_rad, rec_human_deg, consensus, cross_human_deg."""
        was = model.training
        model.eval()
        try:
            d = self.data
            zh = encode(model, "human", d.z_human(self.glue_h))
            zr = encode(model, "robot", d.z_robot(self.glue_q))
            cross_q = self._robot_out(decode(model, "robot", zh))
            rec_q = self._robot_out(decode(model, "robot", encode(model, "robot", d.z_robot(self.robot_q))))
            rec_h = self._human_out(decode(model, "human", encode(model, "human", d.z_human(self.human))))
            return {"cross_rad": float(np.abs(cross_q - self.glue_q).mean()),
                    "cross_human_deg": bone_angle_deg(self.glue_h, self._human_out(decode(model, "human", zr))),
                    "consensus": float(np.linalg.norm(zh - zr, axis=1).mean()),
                    "rec_robot_rad": float(np.abs(rec_q - self.robot_q).mean()),
                    "rec_human_deg": bone_angle_deg(self.human, rec_h)}
        finally:
            model.train(was)

    def full(self, model: nn.Module, kin, bank_codes: np.ndarray | None = None) -> dict[str, float]:
        """`quick` plus FK hand errors (mm), the k = 1 bank look-up and the glue training-set cross error."""
        from scipy.spatial import cKDTree

        was = model.training
        model.eval()
        try:
            out = self.quick(model)
            cross_q = kin.clip(self._cross(model, self.glue_h))
            true_hands = kin.joi_positions_many(self.glue_q)[:, HAND_ROWS]  # (V, 2, 3)
            out["cross_rad"] = float(np.abs(cross_q - self.glue_q).mean())
            out["cross_hand_mm"] = _hand_mm(kin, cross_q, true_hands)
            rec_q = kin.clip(self._robot_out(decode(model, "robot",
                                                    encode(model, "robot", self.data.z_robot(self.robot_q)))))
            out["rec_robot_rad"] = float(np.abs(rec_q - self.robot_q).mean())
            out["rec_robot_hand_mm"] = _hand_mm(kin, rec_q, kin.joi_positions_many(self.robot_q)[:, HAND_ROWS])
            if bank_codes is None:
                bank_codes = encode(model, "robot", self.data.z_robot(self.data.robot_q))
            _, nearest = cKDTree(bank_codes).query(encode(model, "human", self.data.z_human(self.glue_h)), k=1)
            knn_q = self.data.robot_q[nearest]
            out["knn1_rad"] = float(np.abs(knn_q - self.glue_q).mean())
            out["knn1_hand_mm"] = _hand_mm(kin, knn_q, true_hands)
            train_q = kin.clip(self._cross(model, self.glue_train_h))
            out["train_cross_rad"] = float(np.abs(train_q - self.glue_train_q).mean())
            out["glue_val_pairs"] = int(len(self.glue_h))
            out["glue_val_is_train"] = bool(self.glue_val_from_train)
            return out
        finally:
            model.train(was)


def _hand_mm(kin, q: np.ndarray, true_hands: np.ndarray) -> float:
    hands = kin.joi_positions_many(q)[:, HAND_ROWS]  # (B, 2, 3)
    return float(np.linalg.norm(hands - true_hands, axis=-1).mean() * 1e3)
