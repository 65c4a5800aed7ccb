"""Pure algorithms on numpy, scipy, pinocchio (with coal) and python-fcl. No rclpy, no torch.

The main objects of the subpackages are importable from here too (`from lwl2_ros.core import FeasibilityChecker`),
each imported on first use (`_lazy`)."""

from __future__ import annotations

from lwl2_ros.core._lazy import lazy_exports

TYPE_CHECKING = False  # (True for type checkers; saves importing typing)

__all__ = [
    # errors and the verdict path
    "CapsuleFileError", "ConfigError", "Lwl2Error", "PoseError", "ResolveError", "RobotModelError",
    "RobotNotFoundError", "UrdfError", "NativeError", "verdict_path",
    # robot
    "RobotSpec", "available_robots", "load_robot", "RobotKinematics", "IkConfig", "IkRetargeter", "TargetBuilder",
    "Skeleton", "SkeletonError",
    # collision
    "CapsuleModel", "CoalExactChecker", "FclExactChecker",
    # safety
    "FeasibilityChecker", "FeasibilityReport", "StreamFeasibility", "SweptChecker", "SweptResult", "LineChecker",
    "line_is_free", "Command", "CommandLimiter", "Pacer", "VelocityGate", "Reason", "Refusal",
    # retarget
    "FeatureStats", "skeleton_features", "LookupResult", "Lwl2Lookup", "PoseBank", "JoiRefiner", "FrameRetargeter",
    "StreamingRetargeter", "PoseGraph", "build_pose_graph",
    # data
    "LadppBatchSampler", "ladpp_select", "augment_poses",
]

if TYPE_CHECKING:
    from lwl2_ros.core.collision.capsules import CapsuleModel
    from lwl2_ros.core.collision.exact_collision import CoalExactChecker, FclExactChecker
    from lwl2_ros.core.data.augment import augment_poses
    from lwl2_ros.core.data.ladpp import LadppBatchSampler, ladpp_select
    from lwl2_ros.core.errors import (
        CapsuleFileError,
        ConfigError,
        Lwl2Error,
        PoseError,
        ResolveError,
        RobotModelError,
        RobotNotFoundError,
        UrdfError,
    )
    from lwl2_ros.core.native import NativeError, verdict_path
    from lwl2_ros.core.retarget.features import FeatureStats, skeleton_features
    from lwl2_ros.core.retarget.frame_retarget import FrameRetargeter
    from lwl2_ros.core.retarget.joi_refine import JoiRefiner
    from lwl2_ros.core.retarget.lwl2_lookup import LookupResult, Lwl2Lookup, PoseBank
    from lwl2_ros.core.retarget.pose_graph import PoseGraph, build_pose_graph
    from lwl2_ros.core.retarget.streaming import StreamingRetargeter
    from lwl2_ros.core.robot.ik import IkConfig, IkRetargeter
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.core.robot.robot_spec import RobotSpec, available_robots, load_robot
    from lwl2_ros.core.robot.skeleton import Skeleton, SkeletonError
    from lwl2_ros.core.robot.targets import TargetBuilder
    from lwl2_ros.core.safety.command_stream import Command, CommandLimiter
    from lwl2_ros.core.safety.feasibility import FeasibilityChecker, FeasibilityReport
    from lwl2_ros.core.safety.refusal import Reason, Refusal
    from lwl2_ros.core.safety.segment_check import LineChecker, line_is_free
    from lwl2_ros.core.safety.stream_feasibility import StreamFeasibility
    from lwl2_ros.core.safety.swept import SweptChecker, SweptResult
    from lwl2_ros.core.safety.velocity_gate import Pacer, VelocityGate
else:
    __getattr__, __dir__ = lazy_exports(__name__, {
        ".errors": ("CapsuleFileError", "ConfigError", "Lwl2Error", "PoseError", "ResolveError", "RobotModelError",
                    "RobotNotFoundError", "UrdfError"),
        ".native": ("NativeError", "verdict_path"),
        ".robot.robot_spec": ("RobotSpec", "available_robots", "load_robot"),
        ".robot.kinematics": ("RobotKinematics",),
        ".robot.ik": ("IkConfig", "IkRetargeter"),
        ".robot.targets": ("TargetBuilder",),
        ".robot.skeleton": ("Skeleton", "SkeletonError"),
        ".collision.capsules": ("CapsuleModel",),
        ".collision.exact_collision": ("CoalExactChecker", "FclExactChecker"),
        ".safety.feasibility": ("FeasibilityChecker", "FeasibilityReport"),
        ".safety.stream_feasibility": ("StreamFeasibility",),
        ".safety.swept": ("SweptChecker", "SweptResult"),
        ".safety.segment_check": ("LineChecker", "line_is_free"),
        ".safety.command_stream": ("Command", "CommandLimiter"),
        ".safety.velocity_gate": ("Pacer", "VelocityGate"),
        ".safety.refusal": ("Reason", "Refusal"),
        ".retarget.features": ("FeatureStats", "skeleton_features"),
        ".retarget.lwl2_lookup": ("LookupResult", "Lwl2Lookup", "PoseBank"),
        ".retarget.joi_refine": ("JoiRefiner",),
        ".retarget.frame_retarget": ("FrameRetargeter",),
        ".retarget.streaming": ("StreamingRetargeter",),
        ".retarget.pose_graph": ("PoseGraph", "build_pose_graph"),
        ".data.ladpp": ("LadppBatchSampler", "ladpp_select"),
        ".data.augment": ("augment_poses",),
    })
