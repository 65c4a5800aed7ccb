"""`lwl2 mocap serve-natnet CLIP`: a NatNet server (the OptiTrack Motive protocol) streaming a clip as a Motive
skeleton on the command and data ports, so `natnet_bridge` (or any NatNet client) can be tried without Motive.

CLIP is a BVH file or a DeepMimic clip (file or name, e.g. `humanoid3d_punch`). Unicast by default: frames go to
every client that connected (as Motive's unicast mode sends them); `--multicast GROUP` sends them to the group's
data port instead. Ends after `--seconds`, at the clip's end without `--loop`, or on Ctrl-C.
"""

from __future__ import annotations

import argparse
import signal
import threading
import time

from .common import console


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from lwl2_ros.sim.natnet_server import DEFAULT_COMMAND_PORT, DEFAULT_DATA_PORT, VERSIONS

    parser.add_argument("clip", help="BVH file or DeepMimic clip (file or name, e.g. humanoid3d_punch)")
    parser.add_argument("--rate", type=float, default=0.0, help="frame rate [Hz] (default: the clip's own)")
    parser.add_argument("--port", type=int, default=DEFAULT_COMMAND_PORT,
                        help=f"command port (default {DEFAULT_COMMAND_PORT})")
    parser.add_argument("--data-port", type=int, default=DEFAULT_DATA_PORT,
                        help=f"data port of the multicast frames (default {DEFAULT_DATA_PORT})")
    parser.add_argument("--multicast", default=None, metavar="GROUP",
                        help="stream to this multicast group (Motive's default 239.255.42.99) instead of unicast")
    parser.add_argument("--address", default="127.0.0.1", help="local address to serve on (default 127.0.0.1)")
    parser.add_argument("--natnet-version", choices=VERSIONS, default="4.1",
                        help="NatNet protocol version (default 4.1, Motive 3.1)")
    parser.add_argument("--seconds", type=float, default=0.0, help="stop after this long [s] (default: the clip's end)")
    parser.add_argument("--loop", action="store_true", help="start the clip again at its end")
    parser.add_argument("--latency-ms", type=float, default=0.0,
                        help="capture → transmit delay written in the frames, as Motive's processing (default 0)")
    parser.add_argument("--skeleton-name", default="Skeleton1", help="the skeleton asset's name (default Skeleton1)")


def run(args: argparse.Namespace) -> int:
    from lwl2_ros.io.mocap import load_clip
    from lwl2_ros.sim.natnet_server import MotiveRig, NatNetServer, ServerConfig

    from .main import print_json

    out = console()
    skel = load_clip(args.clip)
    rig = MotiveRig.from_clip(skel)
    cfg = ServerConfig(rate=args.rate, command_port=args.port, data_port=args.data_port, multicast=args.multicast,
                       local_ip=args.address, version=args.natnet_version, loop=args.loop, seconds=args.seconds,
                       latency_s=args.latency_ms / 1e3, skeleton_name=args.skeleton_name)
    server = NatNetServer(rig, cfg)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stop.set())
    how = f"multicast {args.multicast}:{args.data_port}" if args.multicast else "unicast"
    out.print(f"NatNet {cfg.version} server on {args.address}:{args.port} ({how}): {skel.source}, "
              f"{len(rig.bones)} bones ({', '.join(b.name for b in rig.bones)}), {server.rate:g} Hz"
              + (", looping" if args.loop else ""), markup=False)
    started = time.monotonic()
    with server:
        while not stop.is_set() and not server.wait(0.2):
            pass
    wall = time.monotonic() - started
    unicast = len(server.clients) if not args.multicast else None
    out.print(f"made {server.frames} frames, sent {server.sent} in {wall:.1f} s; requests {server.requests}",
              markup=False)
    if args.json:
        print_json({"clip": skel.source, "rate_hz": server.rate, "frames": server.frames, "sent": server.sent,
                    "wall_s": wall, "bones": [b.name for b in rig.bones], "natnet_version": cfg.version,
                    "multicast": args.multicast, "unicast_clients": unicast,
                    "requests": {str(k): v for k, v in server.requests.items()}})
    return 0
