"""The robot and the human it follows: robot folders and URDFs, kinematics, IK, joint targets, the skeleton type and
its plausibility."""

from __future__ import annotations

from lwl2_ros.core._lazy import lazy_exports

TYPE_CHECKING = False  # (True for type checkers; saves importing typing)

__all__ = [
    "JOI_NAMES", "CapsuleSpec", "CollisionFilterSpec", "RobotSpec", "available_robots", "load_capsules", "load_robot",
    "models_dirs", "CollisionPrimitive", "JointInfo", "UrdfModel", "read_urdf", "RobotKinematics", "IkClipResult",
    "IkConfig", "IkRetargeter", "TargetBuilder", "KEYPOINTS", "Skeleton", "SkeletonError", "DEFAULT_BOUNDS",
    "DEFAULT_FRAME_IDS", "PlausibilityBounds", "frame_id_problem", "implausible_frames", "why_implausible",
]

if TYPE_CHECKING:
    from lwl2_ros.core.robot.ik import IkClipResult, IkConfig, IkRetargeter
    from lwl2_ros.core.robot.kinematics import RobotKinematics
    from lwl2_ros.core.robot.plausibility import (
        DEFAULT_BOUNDS,
        DEFAULT_FRAME_IDS,
        PlausibilityBounds,
        frame_id_problem,
        implausible_frames,
        why_implausible,
    )
    from lwl2_ros.core.robot.robot_spec import (
        JOI_NAMES,
        CapsuleSpec,
        CollisionFilterSpec,
        RobotSpec,
        available_robots,
        load_capsules,
        load_robot,
        models_dirs,
    )
    from lwl2_ros.core.robot.skeleton import KEYPOINTS, Skeleton, SkeletonError
    from lwl2_ros.core.robot.targets import TargetBuilder
    from lwl2_ros.core.robot.urdf_model import CollisionPrimitive, JointInfo, UrdfModel, read_urdf
else:
    __getattr__, __dir__ = lazy_exports(__name__, {
        ".robot_spec": ("JOI_NAMES", "CapsuleSpec", "CollisionFilterSpec", "RobotSpec", "available_robots",
                        "load_capsules", "load_robot", "models_dirs"),
        ".urdf_model": ("CollisionPrimitive", "JointInfo", "UrdfModel", "read_urdf"),
        ".kinematics": ("RobotKinematics",),
        ".ik": ("IkClipResult", "IkConfig", "IkRetargeter"),
        ".targets": ("TargetBuilder",),
        ".skeleton": ("KEYPOINTS", "Skeleton", "SkeletonError"),
        ".plausibility": ("DEFAULT_BOUNDS", "DEFAULT_FRAME_IDS", "PlausibilityBounds", "frame_id_problem",
                          "implausible_frames", "why_implausible"),
    })
