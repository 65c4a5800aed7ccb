#!/usr/bin/env python3
"""Author this project's robot model folders from the kinematic facts in ../shared/robots/kinematics.

Writes, per robot, `models/<robot>/<robot>.urdf`, `capsules.yaml` and `robot.yaml`: joints come from the
tabulated joint facts, visual boxes from the mesh bounding boxes, and collision boxes are inscribed in the
suggested capsules (clipped to the link's bounding box) so that the capsules enclose the URDF collision
geometry by construction. That is COMAN's final geometry (no real meshes at hand).

Theo has ROBOTIS' real meshes: after authoring its folder this runs `tools/fit_capsules.py` on it, which
copies the meshes, fits the capsules to them and replaces the URDF's visual and collision geometry (see
there). Both steps together regenerate the committed folders.

Usage:  python tools/author_robot_models.py [--facts ../shared/robots/kinematics] [--out models]
                                            [--description ../shared/robots/thormang3_description]
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import yaml

ROBOTS = {
    # robot folder: (facts file, selection of controlled joints, display name)
    "theo": ("theo_thormang3.yaml", "theo_13", "Theo (ROBOTIS THORMANG3 upper body)"),  # then fit_capsules.py
    "coman": ("coman.yaml", "coman_12", "COMAN (IIT/ADVR, upper body)"),
}
CROSS_FRACTION = 0.65  # half-width of an inscribed box's cross-section, as a fraction of the radius
LINK_MASS_KG = 0.5  # placeholder inertial: these models are kinematic, not dynamic
CLEARANCE_MARGIN_M = 0.01  # default clearance margin of a robot folder (README "Robot models": why 1 cm)
FITTED = ("theo",)  # robots whose capsules tools/fit_capsules.py fits to the real meshes


def fmt(values) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def inscribed_box(a: np.ndarray, b: np.ndarray, radius: float,
                  bbox_min: np.ndarray | None, bbox_max: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned box (centre, half extents) inside the capsule (a, b, radius), clipped to the bbox."""
    centre = (a + b) / 2.0  # (3,)
    seg = b - a
    length = float(np.linalg.norm(seg))
    if length > 1e-9:
        axis = int(np.argmax(np.abs(seg)))
        off_axis = np.delete(np.abs(seg), axis)
        if np.any(off_axis > 1e-9):
            raise ValueError(f"capsule segment {a}->{b} is not axis-aligned")
    else:
        axis = 2
    clip = np.full(3, np.inf)
    if bbox_min is not None:
        clip = np.minimum(centre - bbox_min, bbox_max - centre)
        clip = np.maximum(clip, 0.3 * radius)  # a capsule centre near a bbox face still gets a box
    half = np.zeros(3)
    cross = [i for i in range(3) if i != axis]
    for i in cross:
        half[i] = min(CROSS_FRACTION * radius, clip[i])
    end_reach = 0.97 * math.sqrt(max(radius**2 - half[cross[0]] ** 2 - half[cross[1]] ** 2, 0.0))
    half[axis] = min(length / 2.0 + end_reach, clip[axis])
    return centre, half


def box_xml(tag: str, centre: np.ndarray, size: np.ndarray, colour: str | None = None) -> str:
    material = f'\n      <material name="{colour}"/>' if colour else ""
    return (f'    <{tag}>\n      <origin xyz="{fmt(centre)}" rpy="0 0 0"/>\n'
            f'      <geometry><box size="{fmt(size)}"/></geometry>{material}\n    </{tag}>\n')


def author(robot: str, facts_dir: Path, out_dir: Path) -> None:
    facts_file, selection, title = ROBOTS[robot]
    facts = yaml.safe_load((facts_dir / facts_file).read_text())
    joints = facts["joints_upper_body_chain_order"]
    bboxes = facts["mesh_bounding_boxes_link_frame"]
    capsules = [c for c in facts["capsules_suggested"] if not c.get("optional")]
    links = [facts["base_link"]] + [j["child"] for j in joints]
    caps_by_link: dict[str, list[dict]] = {}
    for cap in capsules:
        caps_by_link.setdefault(cap["link"], []).append(cap)

    parts = [f'<?xml version="1.0"?>\n<!-- {title}: authored by tools/author_robot_models.py from tabulated '
             f'kinematic facts; see README.md. Primitive geometry only. -->\n<robot name="{robot}">\n',
             '  <material name="body"><color rgba="0.75 0.75 0.78 1"/></material>\n',
             '  <material name="shell"><color rgba="0.2 0.35 0.6 1"/></material>\n']
    for link in links:
        parts.append(f'  <link name="{link}">\n')
        parts.append(f'    <inertial>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n      <mass value="{LINK_MASS_KG}"/>\n'
                     '      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>\n'
                     '    </inertial>\n')
        box = bboxes.get(link)
        bmin = bmax = None
        if box is not None:
            bmin, bmax = np.array(box["bbox_min"], float), np.array(box["bbox_max"], float)
            parts.append(box_xml("visual", (bmin + bmax) / 2.0, np.maximum(bmax - bmin, 1e-3), "body"))
        for cap in caps_by_link.get(link, []):
            centre, half = inscribed_box(np.array(cap["a"], float), np.array(cap["b"], float),
                                         float(cap["radius"]), bmin, bmax)
            parts.append(box_xml("collision", centre, 2.0 * half))
        parts.append("  </link>\n")
    for j in joints:
        parts.append(f'  <joint name="{j["name"]}" type="{j["type"]}">\n'
                     f'    <parent link="{j["parent"]}"/>\n    <child link="{j["child"]}"/>\n'
                     f'    <origin xyz="{fmt(j["origin_xyz"])}" rpy="{fmt(j["origin_rpy"])}"/>\n')
        if j["type"] == "revolute":
            parts.append(f'    <axis xyz="{fmt(j["axis"])}"/>\n'
                         f'    <limit lower="{j["lower"]:.6g}" upper="{j["upper"]:.6g}" '
                         f'velocity="{j["velocity"]:.6g}" effort="{j["effort"]:.6g}"/>\n')
        parts.append("  </joint>\n")
    parts.append("</robot>\n")
    folder = out_dir / robot
    folder.mkdir(parents=True, exist_ok=True)
    (folder / f"{robot}.urdf").write_text("".join(parts))

    cap_doc = {
        "schema": 1,
        "robot": robot,
        "source": f"capsules_suggested of ../shared/robots/kinematics/{facts_file} (link frames)",
        "capsules": [{"name": c["name"], "link": c["link"], "a": [float(v) for v in c["a"]],
                      "b": [float(v) for v in c["b"]], "radius": float(c["radius"])} for c in capsules],
    }
    (folder / "capsules.yaml").write_text("# Capsules: segment end points a, b in the link frame [m], radius [m].\n"
                                          + yaml.safe_dump(cap_doc, sort_keys=False, default_flow_style=None))
    joi = {k: v for k, v in facts["joints_of_interest"].items() if k in
           ("root", "r_shoulder", "r_elbow", "r_hand", "l_shoulder", "l_elbow", "l_hand")}
    robot_doc = {
        "schema": 1,
        "name": robot,
        "title": title,
        "urdf": f"{robot}.urdf",
        "capsules": "capsules.yaml",
        "base_link": facts["base_link"],
        "controlled_joints": list(facts["selections"][selection]["joints"]),
        "joint_selections": {name: list(sel["joints"]) for name, sel in facts["selections"].items()},
        "locked_joint_values": {},
        "joints_of_interest": joi,
        "hand_tips": {"r_hand": facts["joints_of_interest"]["alt_hand_tip"][0],
                      "l_hand": facts["joints_of_interest"]["alt_hand_tip"][1]},
        "collision": {
            "max_joints_apart": 2,
            "exclude_zero_pose_overlap": True,
            "allowed_pairs": [],
            "clearance_margin_m": CLEARANCE_MARGIN_M,
        },
        "control_period_s": 0.008,
        "source": facts["source"],
    }
    (folder / "robot.yaml").write_text(f"# {title}: robot configuration for lwl2_ros.\n"
                                       + yaml.safe_dump(robot_doc, sort_keys=False, default_flow_style=None,
                                                        width=110))
    print(f"wrote {folder}: {len(links)} links, {len(joints)} joints, {len(capsules)} capsules")


def main() -> None:
    here = Path(__file__).resolve().parent.parent
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--facts", type=Path, default=here.parent / "shared" / "robots" / "kinematics")
    parser.add_argument("--out", type=Path, default=here / "models")
    parser.add_argument("--description", type=Path,
                        default=here.parent / "shared" / "robots" / "thormang3_description",
                        help="ROBOTIS' THORMANG3 description (xacro + meshes) for tools/fit_capsules.py")
    args = parser.parse_args()
    for robot in ROBOTS:
        author(robot, args.facts, args.out)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import fit_capsules

    for robot in FITTED:
        fit_capsules.main(["--description", str(args.description), "--robot-dir", str(args.out / robot)])


if __name__ == "__main__":
    main()
