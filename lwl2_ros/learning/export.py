"""Export a trained shared-latent model to a run-time model folder (read by `lwl2_ros.io.model_artifacts`):

  encoder_human.onnx   features (B, 15) raw    → z (B, z)      the mocap encoder Q_h
  encoder_robot.onnx   q (B, n) raw [rad]      → z (B, z)      the robot encoder Q_r
  decoder_robot.onnx   z (B, z)                → q (B, n) [rad] the robot decoder P_r (not clipped to limits)
  pose_bank.npz        q (M, n) float32 feasible robot-domain poses, z (M, z) float32 their codes Q_r(q)
  manifest.json        schema, robot, joints, latent_dim, statistics, files with sha256, the safety model the bank
                       was checked for (`safety_model`, `core/safety/safety_model.py`), configs, metrics, data

Every bank pose is stored as float32 values within the joint limits (rounded inwards where float32 rounding would
put a pose on a limit outside it) and checked feasible (limits, capsules with the robot's margin, exact geometry)
against the robot's current safety model; infeasible ones are left out (`pose_bank.infeasible_dropped`), so the
look-up's k = 1 answer, a bank pose, is always feasible for the model recorded in the manifest.

The z-scoring of inputs (and un-z-scoring of the decoder's output) is inside the ONNX graphs, so run-time
code feeds raw features and joint angles; the statistics are in the manifest too. Each graph has a dynamic
batch axis and is checked against torch with onnxruntime (max abs difference ≤ `tol`, default 1e-5).
Every file is written to a temporary name and renamed; the manifest is written last.
"""

from __future__ import annotations

import datetime
import io
import json
import os
import warnings
from pathlib import Path

import numpy as np
import torch
from torch import nn

from lwl2_ros.core.data.model_manifest import MODEL_FILES, REQUIRED_FILES, sign_files, write_manifest
from lwl2_ros.core.data.model_manifest import sha256_file as sha256_file  # (re-exported: the export tests use it)
from lwl2_ros.core.errors import Lwl2Error
from lwl2_ros.core.retarget.features import FeatureStats

from .checkpoint import Checkpoint
from .data import TrainData

MODEL_SCHEMA_VERSION = 1
ONNX_OPSET = 17
FILES = {key: MODEL_FILES[key] for key in REQUIRED_FILES}
IO_NAMES = {"encoder_human": ("features", "z"), "encoder_robot": ("q", "z"), "decoder_robot": ("z", "q")}


class ExportError(Lwl2Error):
    """ONNX export failed or its outputs differ from torch beyond the tolerance."""


class Standardized(nn.Module):
    """raw x → (x − μ_in) / σ_in → inner → (optionally) y σ_out + μ_out: the graph that is exported."""

    def __init__(self, inner: nn.Module, stats_in: FeatureStats | None, stats_out: FeatureStats | None):
        super().__init__()
        self.inner = inner
        self.has_in, self.has_out = stats_in is not None, stats_out is not None
        for name, stats in (("in", stats_in), ("out", stats_out)):
            if stats is not None:
                self.register_buffer(f"{name}_mean", torch.tensor(stats.mean, dtype=torch.float32))
                self.register_buffer(f"{name}_std", torch.tensor(stats.std, dtype=torch.float32))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.has_in:
            x = (x - self.in_mean) / self.in_std  # (B, dim)
        y = self.inner(x)
        if self.has_out:
            y = y * self.out_std + self.out_mean  # (B, dim)
        return y


def run_time_modules(model: nn.Module, stats: dict[str, FeatureStats]) -> dict[str, nn.Module]:
    """The three exported graphs as torch modules on raw inputs (eval mode)."""
    model.eval()
    return {"encoder_human": Standardized(model.export_encoder("human"), stats["human_features"], None).eval(),
            "encoder_robot": Standardized(model.export_encoder("robot"), stats["robot_q"], None).eval(),
            "decoder_robot": Standardized(model.export_decoder("robot"), None, stats["robot_q"]).eval()}


def onnx_bytes(module: nn.Module, in_dim: int, names: tuple[str, str], opset: int = ONNX_OPSET) -> bytes:
    """Serialised ONNX of a (B, in_dim) → (B, out) module with a dynamic batch axis."""
    buf = io.BytesIO()
    example = torch.zeros(2, in_dim, dtype=torch.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the TorchScript exporter's deprecation notice
        try:
            torch.onnx.export(module, (example,), buf, input_names=[names[0]], output_names=[names[1]],
                              dynamic_axes={names[0]: {0: "batch"}, names[1]: {0: "batch"}}, opset_version=opset,
                              dynamo=False)
        except Exception as err:  # the exporter raises many kinds
            raise ExportError(f"ONNX export of {type(module.inner).__name__} failed: {err}") from None
    return buf.getvalue()


def onnx_max_diff(data: bytes, module: nn.Module, x: np.ndarray) -> float:
    """max |onnxruntime(x) − torch(x)| for x (B, in) float32."""
    from lwl2_ros.io.model_artifacts import onnxruntime

    ort = onnxruntime()
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    sess = ort.InferenceSession(data, opts, providers=["CPUExecutionProvider"])
    got = sess.run(None, {sess.get_inputs()[0].name: x.astype(np.float32)})[0]
    with torch.no_grad():
        want = module(torch.from_numpy(x.astype(np.float32))).numpy()
    return float(np.abs(got - want).max())


def float32_within(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """(M, n) poses as float32 values within [lower, upper] (n,): clipped, then each value that float32 rounding put
    outside a limit moved one float32 step inwards."""
    q32 = np.clip(np.asarray(q, dtype=float), lower, upper).astype(np.float32)  # (M, n)
    for _ in range(4):  # one step suffices; a few for safety against odd limits
        hi = q32.astype(float) > upper
        lo = q32.astype(float) < lower
        if not (hi.any() or lo.any()):
            break
        q32[hi] = np.nextafter(q32[hi], np.float32(-np.inf))
        q32[lo] = np.nextafter(q32[lo], np.float32(np.inf))
    return q32


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def export_model_folder(model: nn.Module, checkpoint: Checkpoint, data: TrainData, out_dir: Path,
                        metrics: dict | None = None, tol: float = 1e-5, check_rows: np.ndarray | None = None,
                        checker=None) -> dict:
    """Write the model folder of the module docstring; returns its manifest.

    `check_rows` picks the robot-domain rows (and, modulo its size, mocap rows) used for the torch/ONNX check;
    default the first 512 of each set. `checker`: the robot's `FeasibilityChecker` the bank is checked with (default
    one built for `checkpoint.robot`).
    """
    import onnx

    import lwl2_ros
    from lwl2_ros.core.safety.safety_model import signed
    from lwl2_ros.io.model_artifacts import onnxruntime

    ort = onnxruntime()
    if checker is None:
        from lwl2_ros.core.robot.kinematics import RobotKinematics
        from lwl2_ros.core.safety.feasibility import FeasibilityChecker

        checker = FeasibilityChecker(RobotKinematics(checkpoint.robot))
    kin = checker.kin
    if kin.spec.name != checkpoint.robot or list(kin.joint_names) != list(checkpoint.joint_names):
        raise ExportError(f"the checker is for robot {kin.spec.name!r} with joints {list(kin.joint_names)}, the "
                          f"checkpoint for {checkpoint.robot!r} with {list(checkpoint.joint_names)}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stats = {k: FeatureStats.from_dict(v) for k, v in checkpoint.statistics.items()}
    modules = run_time_modules(model, stats)
    rows = np.arange(min(512, len(data.robot_q))) if check_rows is None else np.asarray(check_rows)
    samples = {"encoder_human": data.human[rows % len(data.human)].astype(np.float32),  # (B, 15)
               "encoder_robot": data.robot_q[rows].astype(np.float32),  # (B, n)
               "decoder_robot": np.random.default_rng(0).standard_normal((len(rows), model.latent_dim))
               .astype(np.float32)}  # (B, z)
    diffs = {}
    for key, module in modules.items():
        blob = onnx_bytes(module, samples[key].shape[1], IO_NAMES[key])
        diffs[key] = onnx_max_diff(blob, module, samples[key])
        if not diffs[key] <= tol:
            raise ExportError(f"{FILES[key]}: onnxruntime and torch differ by {diffs[key]:.3g} > {tol:g}")
        _write_atomic(out_dir / FILES[key], blob)

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    enc = ort.InferenceSession(str(out_dir / FILES["encoder_robot"]), opts, providers=["CPUExecutionProvider"])
    bank_q = float32_within(data.robot_q, kin.lower, kin.upper)  # (M, n)
    feasible = np.fromiter((checker.is_feasible(q) for q in bank_q.astype(float)), bool, len(bank_q))  # (M,)
    dropped = int((~feasible).sum())
    bank_q = bank_q[feasible]
    if not len(bank_q):
        raise ExportError(f"no robot-domain pose of the dataset is feasible for robot {kin.spec.name!r}'s current "
                          f"safety model; rebuild the dataset (`lwl2 dataset build --robot {kin.spec.name} --force`)")
    bank_z = np.concatenate([enc.run(None, {"q": bank_q[i:i + 65536]})[0]
                             for i in range(0, len(bank_q), 65536)]).astype(np.float32)  # (M, z)
    buf = io.BytesIO()
    np.savez(buf, q=bank_q, z=bank_z)
    _write_atomic(out_dir / FILES["pose_bank"], buf.getvalue())

    manifest = {
        "schema_version": MODEL_SCHEMA_VERSION,
        "method": checkpoint.method,
        "robot": checkpoint.robot,
        "joint_names": list(checkpoint.joint_names),
        "latent_dim": int(model.latent_dim),
        "feature_dim": int(checkpoint.dims["human"]),
        "statistics": {k: checkpoint.statistics[k] for k in ("human_features", "robot_q")},
        "files": {},
        "onnx": {"opset": ONNX_OPSET, "io": {k: {"input": v[0], "output": v[1]} for k, v in IO_NAMES.items()},
                 "normalization": "inside the graphs: inputs are raw features / joint angles, outputs raw q",
                 "max_abs_diff_vs_torch": diffs, "tolerance": tol},
        "pose_bank": {"poses": int(len(bank_q)), "source": "robot_domain stage of the dataset store",
                      "infeasible_dropped": dropped,
                      "arrays": {"q": "(M, n) float32 rad", "z": "(M, latent_dim) float32 = encoder_robot(q)"}},
        "model_config": checkpoint.model_config,
        "train_config": checkpoint.train_config,
        "metrics": metrics if metrics is not None else checkpoint.metrics,
        "training": {"steps": int(checkpoint.step), "best_step": checkpoint.metrics.get("best_step"),
                     "stopped_by": checkpoint.metrics.get("stopped_by"), "checkpoint": "checkpoint.pt"},
        "package_version": lwl2_ros.__version__,
        "versions": {"torch": torch.__version__, "onnx": onnx.__version__, "onnxruntime": ort.__version__},
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "data": data.sources(),
    }
    stale = out_dir / MODEL_FILES["pose_graph"]
    if stale.exists():  # a graph of an earlier export is for another bank: `lwl2 graph build` makes a new one
        stale.unlink()
    manifest = sign_files(out_dir, manifest, list(FILES))
    manifest = signed(manifest, kin, {"bank_poses": int(len(bank_q)), "graph_nodes": None, "graph_edges": None,
                                      "infeasible": 0, "margin_m": float(checker.capsules.margin),
                                      "verdict_path": "native" if checker.native is not None else "python",
                                      "by": "lwl2 train (export)", "at": manifest["created"]})
    manifest = json.loads(json.dumps(finite(manifest), default=_json_default))
    write_manifest(out_dir, manifest)
    return manifest


def finite(value):
    """JSON-safe copy: NaN and inf become None."""
    if isinstance(value, float) and not np.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [finite(v) for v in value]
    return value


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
