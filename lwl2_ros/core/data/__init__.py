"""Training data and scores: LA-DPP batches, augmentation, the human arm model, metrics and model-folder
manifests."""

from __future__ import annotations

from lwl2_ros.core._lazy import lazy_exports

TYPE_CHECKING = False  # (True for type checkers; saves importing typing)

__all__ = [
    "LadppBatchSampler", "greedy_select_full", "ladpp_select", "min_pairwise_distance", "paper_block_select",
    "augment_poses", "HumanArmModel", "bone_direction_error", "collision_flags", "tracking_error", "ModelFileError",
    "checked_file", "read_manifest", "write_manifest",
]

if TYPE_CHECKING:
    from lwl2_ros.core.data.augment import augment_poses
    from lwl2_ros.core.data.human_arm_model import HumanArmModel
    from lwl2_ros.core.data.ladpp import (
        LadppBatchSampler,
        greedy_select_full,
        ladpp_select,
        min_pairwise_distance,
        paper_block_select,
    )
    from lwl2_ros.core.data.metrics import bone_direction_error, collision_flags, tracking_error
    from lwl2_ros.core.data.model_manifest import ModelFileError, checked_file, read_manifest, write_manifest
else:
    __getattr__, __dir__ = lazy_exports(__name__, {
        ".ladpp": ("LadppBatchSampler", "greedy_select_full", "ladpp_select", "min_pairwise_distance",
                   "paper_block_select"),
        ".augment": ("augment_poses",),
        ".human_arm_model": ("HumanArmModel",),
        ".metrics": ("bone_direction_error", "collision_flags", "tracking_error"),
        ".model_manifest": ("ModelFileError", "checked_file", "read_manifest", "write_manifest"),
    })
