"""Run-time loading of a trained model folder (written by `lwl2 train`) without torch: onnxruntime sessions
for the mocap encoder, the robot encoder and the robot decoder, and the pose bank (feasible robot poses with
their latent codes) for the LWL² look-up.

Integrity, fail loud: every model file is checked against its sha256 in manifest.json (`core/data/model_manifest.py`;
the pose graph too when the folder has one, and a model file the manifest does not list is refused); the robot and joint
names must match the robot the caller runs, and the manifest must record that robot's current safety
model (`core/safety/safety_model.py`: the bank's poses were checked against exactly these capsules, meshes, margin
and limits).
Problems raise `ModelArtifactError` naming the file and what to do; only a folder that does not exist at all is the
separate `ModelFolderMissingError`.
"""

from __future__ import annotations

import threading
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lwl2_ros.core.data.model_manifest import (
    MODEL_FILES,
    REQUIRED_FILES,
    ModelFileError,
    check_unlisted,
    checked_file,
    listed,
    read_manifest,
)
from lwl2_ros.core.retarget.features import FeatureError, FeatureStats

MODEL_SCHEMA_VERSION = 1
_REQUIRED_KEYS = ("schema_version", "method", "robot", "joint_names", "latent_dim", "statistics", "files")


class ModelArtifactError(ModelFileError):
    """A missing, corrupt, tampered or mismatched model folder."""


class ModelFolderMissingError(ModelArtifactError):
    """The model folder does not exist (no model was trained or shipped there)."""


def onnxruntime():
    """The onnxruntime module with its telemetry off (`lwl2_ros/__init__.py` sets ORT_DISABLE_TELEMETRY before it
    loads; the API call also stops the events of a process that imported onnxruntime first)."""
    import onnxruntime as ort

    ort.disable_telemetry_events()
    return ort


@dataclass
class ModelArtifacts:
    """A loaded model folder. Inputs and outputs are raw (the z-scoring is inside the ONNX graphs)."""

    folder: Path
    manifest: dict
    stats: dict[str, FeatureStats]  # "human_features" (15,), "robot_q" (n,)
    sessions: dict  # "encoder_human", "encoder_robot", "decoder_robot" → onnxruntime.InferenceSession
    bank_q: np.ndarray  # (M, n) float64 feasible robot poses [rad] (clipped into the limits when loaded for a robot)
    bank_z: np.ndarray  # (M, z) float32 their codes Q_r(q)
    _input_names: dict = field(default_factory=dict, repr=False)
    _single: dict = field(default_factory=dict, repr=False)  # key → (binding, input (1, d), output (1, m)) buffers
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    @property
    def robot(self) -> str:
        return self.manifest["robot"]

    @property
    def method(self) -> str:
        return self.manifest["method"]

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.manifest["joint_names"])

    @property
    def latent_dim(self) -> int:
        return int(self.manifest["latent_dim"])

    def _run(self, key: str, x: np.ndarray, dim: int, what: str) -> np.ndarray:
        x = np.asarray(x, dtype=np.float32)
        if x.ndim == 1:
            x = x[None]
        if x.ndim != 2 or x.shape[1] != dim:
            raise ModelArtifactError(f"{what} must have shape (B, {dim}), got {np.shape(x)}")
        sess = self.sessions[key]
        if len(x) == 1:  # one frame (the stream): into bound buffers, no feed dict or output list per call
            return self._run_one(key, sess, x)
        name = self._input_names.get(key)
        if name is None:  # get_inputs() builds Python objects on every call: look the name up once
            name = self._input_names[key] = sess.get_inputs()[0].name
        return sess.run(None, {name: np.ascontiguousarray(x)})[0]

    def _run_one(self, key: str, sess, x: np.ndarray) -> np.ndarray:
        """(1, d) → (1, m) through an onnxruntime IO binding to buffers made on first use (cheaper per call
        than `run`: no allocation of inputs and outputs; docs/measurements.md); the answer is a copy."""
        with self._lock:  # (one set of buffers per session)
            single = self._single.get(key)
            if single is None:
                name = sess.get_inputs()[0].name
                first = sess.run(None, {name: np.ascontiguousarray(x)})[0]  # (its shape sizes the output buffer)
                inp, res = np.zeros(x.shape, np.float32), np.zeros(first.shape, first.dtype)
                binding = sess.io_binding()
                binding.bind_cpu_input(name, inp)
                binding.bind_output(sess.get_outputs()[0].name, "cpu", 0, res.dtype, res.shape, res.ctypes.data)
                single = self._single[key] = (binding, inp, res)
            binding, inp, res = single
            inp[...] = x
            sess.run_with_iobinding(binding)
            return res.copy()

    def encode_human(self, features: np.ndarray) -> np.ndarray:
        """(B, 15) raw human pose features (not z-scored) → (B, z) codes."""
        return self._run("encoder_human", features, int(self.manifest.get("feature_dim", 15)), "human features")

    def encode_robot(self, q: np.ndarray) -> np.ndarray:
        """(B, n) joint angles [rad] → (B, z) codes."""
        return self._run("encoder_robot", q, len(self.joint_names), "robot poses")

    def decode_robot(self, z: np.ndarray) -> np.ndarray:
        """(B, z) codes → (B, n) joint angles [rad], not clipped to the joint limits."""
        return self._run("decoder_robot", z, self.latent_dim, "latent codes")


def load_model_folder(path: str | Path, robot=None, *, check_safety: bool = True,
                      with_graph: bool = True) -> ModelArtifacts:
    """Load and verify a model folder. `robot`: None (no robot checks), a robot name or a `RobotKinematics`: the
    manifest's robot and joint names must match it, it must record the robot's current safety model (unless
    `check_safety=False`, for `lwl2 model verify`, which checks the poses themselves), and the bank's stored float32
    poses are clipped into its joint limits (float32 rounding puts a pose that lies on a limit up to ~1e-7 rad
    outside it). `with_graph=False` leaves the pose graph file out of the checks (for the commands that rebuild or
    verify it themselves)."""
    from lwl2_ros.core.safety.safety_model import SafetyModelError, check_recorded

    ort = onnxruntime()
    folder = Path(path)
    if not folder.is_dir():
        raise ModelFolderMissingError(f"model folder not found: {folder}; train one with `lwl2 train --robot R`")
    manifest_path = folder / "manifest.json"
    manifest = read_manifest(folder, ModelArtifactError)
    if manifest.get("schema_version") != MODEL_SCHEMA_VERSION:
        raise ModelArtifactError(f"{manifest_path}: model schema version {manifest.get('schema_version')!r}, this "
                                 f"lwl2_ros reads version {MODEL_SCHEMA_VERSION}; retrain with `lwl2 train`")
    missing = [k for k in _REQUIRED_KEYS if k not in manifest]
    if missing:
        raise ModelArtifactError(f"{manifest_path}: manifest lacks {missing}")
    kin = _check_robot(manifest, robot, manifest_path)
    try:
        stats = {k: FeatureStats.from_dict(manifest["statistics"][k]) for k in ("human_features", "robot_q")}
    except (KeyError, TypeError, FeatureError) as err:
        raise ModelArtifactError(f"{manifest_path}: bad feature statistics ({err})") from None

    optional = [k for k in MODEL_FILES if k not in REQUIRED_FILES and (with_graph or k != "pose_graph")]
    check_unlisted(folder, manifest, ModelArtifactError, keys=[*REQUIRED_FILES, *optional])
    keys = [*REQUIRED_FILES, *(k for k in optional if listed(manifest, k))]
    paths = {key: checked_file(folder, manifest, key, ModelArtifactError) for key in keys}
    if kin is not None and check_safety:
        try:
            check_recorded(manifest, kin, manifest_path, folder)
        except SafetyModelError as err:
            raise ModelArtifactError(str(err)) from None

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    sessions = {}
    for key in ("encoder_human", "encoder_robot", "decoder_robot"):
        try:
            sessions[key] = ort.InferenceSession(str(paths[key]), opts, providers=["CPUExecutionProvider"])
        except Exception as err:  # onnxruntime raises its own Fail / InvalidProtobuf / RuntimeException kinds
            raise ModelArtifactError(f"{paths[key]}: corrupt ONNX model ({type(err).__name__}: "
                                     f"{str(err).splitlines()[0][:200]})") from None
    bank_q, bank_z = read_pose_bank(paths["pose_bank"])
    n, z = len(manifest["joint_names"]), int(manifest["latent_dim"])
    if bank_q.ndim != 2 or bank_q.shape[1] != n or bank_z.shape != (len(bank_q), z) or len(bank_q) == 0:
        raise ModelArtifactError(f"{paths['pose_bank']}: q {bank_q.shape} and z {bank_z.shape} do not fit "
                                 f"{n} joints and latent_dim {z}")
    if not (np.isfinite(bank_q).all() and np.isfinite(bank_z).all()):
        raise ModelArtifactError(f"{paths['pose_bank']}: the pose bank has NaN or infinite values")
    bank_q = bank_q.astype(float)
    if kin is not None:
        bank_q = kin.clip(bank_q)
    art = ModelArtifacts(folder, manifest, stats, sessions, bank_q, bank_z)
    _check_graphs(art, n, z)
    return art


def read_pose_bank(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """(q (M, n), z (M, z)) float32 arrays of a pose bank file; `ModelArtifactError` naming it when unreadable."""
    try:
        with np.load(path) as bank:
            return bank["q"].astype(np.float32), bank["z"].astype(np.float32)
    except (OSError, ValueError, EOFError, KeyError, TypeError, zipfile.BadZipFile, zlib.error) as err:
        raise ModelArtifactError(f"{path}: corrupt pose bank ({type(err).__name__}: {err})") from None


def _check_robot(manifest: dict, robot, where: Path):
    """The robot's `RobotKinematics` (None without a robot) after its name and joints matched the manifest's."""
    if robot is None:
        return None
    name = robot if isinstance(robot, str) else robot.spec.name
    if manifest["robot"] != name:
        raise ModelArtifactError(f"{where}: model is for robot {manifest['robot']!r}, not {name!r}")
    if isinstance(robot, str):
        from lwl2_ros.core.robot.kinematics import RobotKinematics

        robot = RobotKinematics(name)
    if list(manifest["joint_names"]) != list(robot.joint_names):
        raise ModelArtifactError(f"{where}: model joints {manifest['joint_names']} differ from robot {name!r}'s "
                                 f"{list(robot.joint_names)}; retrain for this robot")
    return robot


def _check_graphs(art: ModelArtifacts, n: int, z: int) -> None:
    """The graphs' input/output widths agree with the manifest."""
    want = {"encoder_human": (int(art.manifest.get("feature_dim", 15)), z), "encoder_robot": (n, z),
            "decoder_robot": (z, n)}
    for key, (w_in, w_out) in want.items():
        sess = art.sessions[key]
        got_in, got_out = sess.get_inputs()[0].shape[-1], sess.get_outputs()[0].shape[-1]
        if (isinstance(got_in, int) and got_in != w_in) or (isinstance(got_out, int) and got_out != w_out):
            raise ModelArtifactError(f"{art.folder / art.manifest['files'][key]['file']}: graph maps "
                                     f"{got_in} → {got_out} values, the manifest says {w_in} → {w_out}")
