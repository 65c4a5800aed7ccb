"""`lwl2 bag info BAG`: a bag's topics, message types, counts, time span and size."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", help="rosbag2 folder (with metadata.yaml), or its .mcap or .db3 file")


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.io.bags import bag_info

    from .main import print_json

    info = bag_info(args.bag)
    print(f"{info.path}: {info.storage}, {info.messages} messages, {info.duration_s:.3f} s, "
          f"{info.size_bytes / 1024:.1f} KiB")
    width = max((len(t.topic) for t in info.topics), default=5)
    for t in info.topics:
        print(f"  {t.topic:<{width}}  {t.msgtype:<28} {t.count:>8}{'  latched' if t.latched else ''}")
    for topic, sk in info.skeletons.items():
        print(f"  skeleton {topic}: {sk['joints']} joints at {sk['fps']:g} fps, source {sk['source'] or '?'}, "
              f"license {sk['license'] or '?'}")
    if args.json:
        print_json(info.to_dict())
    return 0
