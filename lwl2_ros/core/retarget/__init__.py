"""Human pose → robot pose: features, the LWL² look-up over the pose bank, refinement toward joint targets, the pose
graph and the streaming retargeter."""

from __future__ import annotations

from lwl2_ros.core._lazy import lazy_exports

TYPE_CHECKING = False  # (True for type checkers; saves importing typing)

__all__ = [
    "FEATURE_NAMES", "FeatureError", "FeatureStats", "frame_features", "robot_features", "skeleton_features",
    "LookupResult", "Lwl2Lookup", "PoseBank", "PoseBankError", "FrameRefinement", "JoiRefiner", "Encoder", "FrameError",
    "FrameRetargeter", "FrameResult", "StreamingRetargeter", "PoseGraph", "PoseGraphError", "bridge_components",
    "build_pose_graph", "feasible_random_poses", "hand_pose_features",
]

if TYPE_CHECKING:
    from lwl2_ros.core.retarget.features import (
        FEATURE_NAMES,
        FeatureError,
        FeatureStats,
        frame_features,
        robot_features,
        skeleton_features,
    )
    from lwl2_ros.core.retarget.frame_retarget import Encoder, FrameError, FrameRetargeter
    from lwl2_ros.core.retarget.joi_refine import FrameRefinement, JoiRefiner
    from lwl2_ros.core.retarget.lwl2_lookup import LookupResult, Lwl2Lookup, PoseBank, PoseBankError
    from lwl2_ros.core.retarget.pose_features import feasible_random_poses, hand_pose_features
    from lwl2_ros.core.retarget.pose_graph import PoseGraph, PoseGraphError, bridge_components, build_pose_graph
    from lwl2_ros.core.retarget.streaming import FrameResult, StreamingRetargeter
else:
    __getattr__, __dir__ = lazy_exports(__name__, {
        ".features": ("FEATURE_NAMES", "FeatureError", "FeatureStats", "frame_features", "robot_features",
                      "skeleton_features"),
        ".lwl2_lookup": ("LookupResult", "Lwl2Lookup", "PoseBank", "PoseBankError"),
        ".joi_refine": ("FrameRefinement", "JoiRefiner"),
        ".frame_retarget": ("Encoder", "FrameError", "FrameRetargeter"),
        ".streaming": ("FrameResult", "StreamingRetargeter"),
        ".pose_graph": ("PoseGraph", "PoseGraphError", "bridge_components", "build_pose_graph"),
        ".pose_features": ("feasible_random_poses", "hand_pose_features"),
    })
