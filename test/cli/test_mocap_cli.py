"""`lwl2 mocap serve-natnet` as a process: the `natnet` client library connects, gets the skeleton description in
Motive's bone names and frames, and the server ends by itself after --seconds."""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import time

import pytest

natnet = pytest.importorskip("natnet")


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.parametrize("multicast", [False, True])
def test_serve_natnet_talks_to_the_natnet_client(multicast):
    port = free_udp_port()
    data_port = free_udp_port()
    cmd = [sys.executable, "-m", "lwl2_ros.cli.main", "mocap", "serve-natnet", "humanoid3d_punch", "--rate", "120",
           "--seconds", "4", "--loop", "--port", str(port), "--data-port", str(data_port), "--json"]
    if multicast:
        cmd += ["--multicast", "239.255.42.99", "--natnet-version", "3.1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    descriptions, frames = [], []
    client = natnet.NatNetClient(server_ip_address="127.0.0.1", local_ip_address="127.0.0.1", command_port=port,
                                 data_port=data_port, use_multicast=multicast)
    client.on_data_description_received_event.handlers.append(descriptions.append)
    client.on_data_frame_received_event.handlers.append(frames.append)
    try:
        deadline = time.monotonic() + 3.0
        while True:  # the process needs a moment to open its port
            try:
                client.connect(timeout=0.5)
                break
            except (TimeoutError, OSError):
                client = natnet.NatNetClient(server_ip_address="127.0.0.1", local_ip_address="127.0.0.1",
                                             command_port=port, data_port=data_port, use_multicast=multicast)
                client.on_data_description_received_event.handlers.append(descriptions.append)
                client.on_data_frame_received_event.handlers.append(frames.append)
                assert time.monotonic() < deadline, "the server never answered"
        assert str(client.server_info.nat_net_protocol_version) == ("3.1.0.0" if multicast else "4.1.0.0")
        client.request_modeldef()
        client.run_async()
        time.sleep(0.5)
    finally:
        client.shutdown()
    out, _ = proc.communicate(timeout=15)
    assert proc.returncode == 0, out
    result = json.loads(out.strip().splitlines()[-1])
    assert result["frames"] == 480 and result["rate_hz"] == 120
    bones = [b.name for b in descriptions[0].skeletons[0].rigid_body_descriptions]
    assert bones == result["bones"] and {"Hip", "LUArm", "LFArm", "LHand", "RThigh"} <= set(bones)
    assert len(frames) > 20 and len(frames[-1].skeletons[0].rigid_bodies) == len(bones)
