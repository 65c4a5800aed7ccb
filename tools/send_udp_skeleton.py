#!/usr/bin/env python3
"""Stream a mocap clip to `udp_bridge` as JSON-over-UDP skeleton packets (the format: `lwl2_ros/io/udp_skeleton.py`).

An example sender: it reads the clip with the project's readers (`lwl2_ros.io.mocap.load_clip`: a BVH file, a
DeepMimic clip file or name, a skeleton bag), sends the seven keypoints and the hips under the project's joint names,
one datagram per frame at `--rate` frames a second, stamped with the send time (`time.time()`).

Usage:  python tools/send_udp_skeleton.py CLIP [--host 127.0.0.1] [--port 9870] [--rate HZ] [--loop] [--count N]
e.g.    python tools/send_udp_skeleton.py walk --port 9870 --rate 60 --loop
"""

from __future__ import annotations

import argparse
import socket
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a source checkout as well


def main(argv: list[str] | None = None) -> int:
    from lwl2_ros.core.errors import Lwl2Error
    from lwl2_ros.io.mocap import load_clip
    from lwl2_ros.io.udp_skeleton import encode_packet, standard_frames

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("clip", help="BVH file, DeepMimic clip file or name (walk, punch, ...), or a skeleton bag")
    parser.add_argument("--host", default="127.0.0.1", help="the bridge's address (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=9870, help="the bridge's UDP port (default 9870)")
    parser.add_argument("--rate", type=float, default=0.0, help="frames a second (default: the clip's frame rate)")
    parser.add_argument("--loop", action="store_true", help="start again at the end (until Ctrl-C)")
    parser.add_argument("--count", type=int, default=0, help="stop after this many packets (0 = the whole clip)")
    parser.add_argument("--frame-id", default="world", help="frame_id of the packets (default world)")
    parser.add_argument("--no-hips", action="store_true", help="send the seven keypoints only")
    args = parser.parse_args(argv)
    try:
        clip = load_clip(args.clip)
    except Lwl2Error as err:
        parser.error(str(err))
    names, frames = standard_frames(clip, include_hips=not args.no_hips)  # (J,), (T, J, 3)
    rate = args.rate or clip.fps
    if not rate > 0:
        parser.error(f"--rate must be > 0, got {args.rate}")
    address = socket.getaddrinfo(args.host, args.port, type=socket.SOCK_DGRAM)[0]
    sock = socket.socket(address[0], socket.SOCK_DGRAM)
    print(f"{clip.source}: {len(frames)} frames of {list(names)} → udp://{args.host}:{args.port} at {rate:g} Hz",
          flush=True)
    sent, due = 0, time.monotonic()
    try:
        while True:
            for pts in frames:
                due += 1.0 / rate
                time.sleep(max(0.0, due - time.monotonic()))
                sock.sendto(encode_packet(names, pts, frame=sent, time_s=time.time(), frame_id=args.frame_id),
                            address[4])
                sent += 1
                if args.count and sent >= args.count:
                    return 0
            if not args.loop:
                return 0
    except KeyboardInterrupt:
        return 0
    finally:
        sock.close()
        print(f"sent {sent} packets", flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
