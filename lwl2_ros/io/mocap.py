"""One entry point for mocap clips: BVH files, DeepMimic clips (by path or by name) and rosbag2 bags."""

from __future__ import annotations

from pathlib import Path

from lwl2_ros.core.robot.skeleton import Skeleton, SkeletonError

from .bvh import read_bvh
from .deepmimic import deepmimic_clips, read_deepmimic

DEFAULT_CLIP = "humanoid3d_dance_a"
BAG_SUFFIXES = (".mcap", ".db3")


class MocapError(SkeletonError):
    """A clip path or name that no reader handles."""


def deepmimic_clip_path(name: str) -> Path:
    """The pybullet_data file of a DeepMimic clip name: `humanoid3d_punch`, `punch` or `punch.txt`."""
    stem = name[:-4] if name.endswith(".txt") else name
    stem = stem if stem.startswith("humanoid3d_") else f"humanoid3d_{stem}"
    clips = {p.stem: p for p in deepmimic_clips()}
    if stem not in clips:
        raise MocapError(f"no DeepMimic clip named {name!r}; shipped clips: "
                         f"{sorted(s.removeprefix('humanoid3d_') for s in clips)}")
    return clips[stem]


def is_bag(p: Path) -> bool:
    """Is `p` a rosbag2 file or folder (by suffix, or a folder holding metadata.yaml)?"""
    return p.suffix.lower() in BAG_SUFFIXES or (p.is_dir() and (p / "metadata.yaml").is_file())


def load_clip(path: str | Path, **options) -> Skeleton:
    """Read a clip into a Skeleton, by what the path is.

    - `.bvh` → `read_bvh(path, **options)`;
    - `.txt` / `.json` → `read_deepmimic(path, **options)`;
    - `.mcap`, `.db3` or a rosbag2 folder (holding metadata.yaml) → `lwl2_ros.io.bags.read_skeleton_bag`;
    - a name that is not an existing file, like `humanoid3d_punch` or `punch` → the DeepMimic clip of that
      name in pybullet_data.
    """
    p = Path(path)
    if is_bag(p):
        from lwl2_ros.io.bags import read_skeleton_bag

        return read_skeleton_bag(p, **options)
    suffix = p.suffix.lower()
    if p.is_file():
        if suffix == ".bvh":
            return read_bvh(p, **options)
        if suffix in (".txt", ".json"):
            return read_deepmimic(p, **options)
        raise MocapError(f"{p}: unknown clip type {suffix or '(no suffix)'!r}; readers: .bvh, .txt/.json "
                         f"(DeepMimic), {', '.join(BAG_SUFFIXES)} or a rosbag2 folder")
    if p.exists():
        raise MocapError(f"{p}: a folder without metadata.yaml is not a rosbag2 bag")
    if len(p.parts) == 1 and suffix in ("", ".txt"):
        return read_deepmimic(deepmimic_clip_path(p.name), **options)
    raise MocapError(f"{p}: no such file")


def builtin_clip(name: str = DEFAULT_CLIP, **options) -> Skeleton:
    """A DeepMimic clip shipped in pybullet_data, by name (`humanoid3d_dance_a`, `punch`, ...)."""
    return read_deepmimic(deepmimic_clip_path(name), **options)
