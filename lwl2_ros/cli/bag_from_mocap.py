"""`lwl2 bag from-mocap CLIP -o BAG`: a rosbag2 of PoseArray skeletons (plus their info message) from a clip."""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from lwl2_ros.io.bags import SKELETON_TOPIC, STORAGES

    parser.add_argument("clip", help="a BVH file, a DeepMimic clip, or a skeleton bag (folder, .mcap or .db3)")
    parser.add_argument("-o", "--output", required=True, metavar="BAG", help="bag folder to create")
    parser.add_argument("--storage", choices=STORAGES, default="mcap", help="storage plugin (default mcap)")
    parser.add_argument("--topic", default=SKELETON_TOPIC, help=f"PoseArray topic to write (default {SKELETON_TOPIC})")
    parser.add_argument("--frame-id", default="world", help="header.frame_id of the messages (default world)")
    parser.add_argument("--input-topic", default=None,
                        help="when CLIP is a bag: its PoseArray topic (default: the only one)")
    parser.add_argument("--allow-nan", action="store_true", help="keep frames with NaN positions")
    parser.add_argument("--force", action="store_true", help="replace BAG if it is an existing rosbag2 folder")


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.io.bags import INFO_SUFFIX, BagError, bag_info, read_skeleton_bag, write_skeleton_bag
    from lwl2_ros.io.mocap import is_bag

    from .main import print_json

    clip, out = Path(args.clip), Path(args.output)
    if out.exists():
        if not args.force:
            raise BagError(f"{out} exists already; pass --force to replace it, or choose another -o")
        if not (out / "metadata.yaml").is_file():
            raise BagError(f"{out} exists and is not a rosbag2 folder (no metadata.yaml); not replacing it")
        if clip.resolve() == out.resolve() or out.resolve() in clip.resolve().parents:
            raise BagError(f"{out} is the input clip; choose another -o")
    if is_bag(clip):
        skeleton = read_skeleton_bag(clip, topic=args.input_topic, allow_nan=args.allow_nan)
    else:
        from lwl2_ros.io.mocap import load_clip

        skeleton = load_clip(clip)
    if out.exists():
        shutil.rmtree(out)
    write_skeleton_bag(skeleton, out, storage=args.storage, topic=args.topic, frame_id=args.frame_id,
                       allow_nan=args.allow_nan)
    summary = bag_info(out)
    duration = (skeleton.n_frames - 1) / skeleton.fps
    print(f"{out}: {skeleton.n_frames} frames x {len(skeleton.names)} joints at {skeleton.fps:g} fps "
          f"({duration:.3f} s) on {args.topic} (+ {args.topic + INFO_SUFFIX}), {args.storage}, "
          f"{summary.size_bytes / 1024:.1f} KiB; source {skeleton.source or '?'}, license {skeleton.license}")
    if args.json:
        print_json({"bag": str(out), "storage": args.storage, "topic": args.topic, "frames": skeleton.n_frames,
                    "joints": len(skeleton.names), "fps": skeleton.fps, "duration_s": duration,
                    "size_bytes": summary.size_bytes, "source": skeleton.source, "license": skeleton.license})
    return 0
