"""The two-machine deployment on loopback: the mocap PC's side and the robot PC's side as two process groups.

Group A (the mocap PC) runs udp_bridge fed by `tools/send_udp_skeleton.py`; group B (the robot PC) runs
retargeter → transition_planner → collision_guard → pybullet_sim. Each group has its own environment, both load
`config/fastdds_two_machines.xml` as `write_two_machines_profile` writes it for 127.0.0.1 (not the tests' loopback
profile), on one random ROS_DOMAIN_ID; so does the observer (Fast DDS reads its profile file once per process: run
alone, this file's observer loads this profile).
"""

from __future__ import annotations

import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import e2e_harness
import numpy as np
import pytest
from e2e_harness import Observer, wait_until

from lwl2_ros.cli.processes import (
    ProcessGroup,
    fastdds_profile,
    package_root,
    profile_env,
    random_domain_id,
    write_two_machines_profile,
)
from lwl2_ros.cli.puppeteer import chain_parameters, start_chain

CHAIN = ["retargeter", "transition_planner", "collision_guard", "pybullet_sim"]
NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"
SEND_S = 8.0
RATE_HZ = 60


def _profile_addresses(profile: Path) -> tuple[list[str], list[str], str]:
    root = ET.parse(profile).getroot()
    white = [a.text or "" for a in root.iter(f"{NS}interfaceWhiteList") for a in a.iter(f"{NS}address")]
    peers = [a.text or "" for a in root.iter(f"{NS}initialPeersList") for a in a.iter(f"{NS}address")]
    builtin = next(root.iter(f"{NS}useBuiltinTransports")).text or ""
    return white, peers, builtin


def _tails(*groups: ProcessGroup) -> None:
    for group in groups:
        for child in group.children.values():
            print(f"----- {child.name} (exit {child.returncode}, {child.stopped_by or 'exited'}) -----\n"
                  f"{child.tail(25)}")


def test_bridge_on_one_machine_chain_on_another(tmp_path, tiny_model, monkeypatch):
    profile = write_two_machines_profile(tmp_path / "fastdds_two_machines.xml", "127.0.0.1")
    white, peers, builtin = _profile_addresses(profile)
    assert white == ["127.0.0.1"] and peers == ["127.0.0.1"] and builtin == "false"  # nothing leaves loopback
    env = profile_env(profile)
    domain = random_domain_id()
    mocap_pc = ProcessGroup(tmp_path / "mocap_pc", domain_id=domain, loopback=False, env=env,
                            stop_waits_s=(3.0, 2.0, 2.0))
    robot_pc = ProcessGroup(tmp_path / "robot_pc", domain_id=domain, loopback=False, env=env,
                            stop_waits_s=(3.0, 2.0, 2.0))
    for group in (mocap_pc, robot_pc):
        assert group.env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(profile.resolve()) != str(fastdds_profile())
        assert group.env["ROS_DOMAIN_ID"] == str(domain)
    monkeypatch.setattr(e2e_harness, "fastdds_profile", lambda: profile)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    observer = None
    try:
        observer = Observer(domain, topics=("/joint_commands", "/lwl2/target"))
        from geometry_msgs.msg import PoseArray

        observer.watch("/mocap/skeleton", PoseArray)
        # the robot PC: the chain, ready before anything is sent
        start_chain(robot_pc, CHAIN, chain_parameters(CHAIN, "theo", model=tiny_model("theo")), "theo",
                    ready_timeout_s=90.0)
        # the mocap PC: the bridge on a free port, then a sender that stops by itself
        mocap_pc.start_node("udp_bridge", {"port": 0})
        found = mocap_pc.wait_for_log("udp_bridge", r"listening on udp://127\.0\.0\.1:(\d+)", 30.0)
        assert found, mocap_pc.get("udp_bridge").tail()
        # discovery across the groups: the observer sees the bridge's publisher, the bridge sees the retargeter
        assert wait_until(lambda: observer.node.count_publishers("/mocap/skeleton") > 0, 30.0), "no bridge in graph"
        assert wait_until(lambda: observer.node.count_subscribers("/mocap/skeleton") >= 2, 30.0)
        time.sleep(1.0)  # the bridge's own side of the match
        sent_from = time.time()
        sender = [sys.executable, str(package_root() / "tools" / "send_udp_skeleton.py"), "walk", "--port",
                  found.group(1), "--rate", str(RATE_HZ), "--loop", "--count", str(int(SEND_S * RATE_HZ))]
        mocap_pc.start("sender", sender)
        assert mocap_pc.wait("sender", SEND_S + 20.0) == 0, mocap_pc.get("sender").tail()
        assert wait_until(lambda: len(observer.get("/joint_commands", sent_from)) > 50, 15.0)
        time.sleep(0.5)  # what is still on its way

        skeletons = observer.get("/mocap/skeleton", sent_from)
        targets = observer.get("/lwl2/target", sent_from)
        _, q, names = observer.positions("/joint_commands", sent_from)
        assert len(skeletons) > 0.5 * SEND_S * RATE_HZ, len(skeletons)  # the bridge's output crossed to B
        assert len(targets) > 0.5 * len(skeletons), (len(targets), len(skeletons))  # ... and the retargeter took it
        assert len(q) > 50 and names and float(np.max(np.ptp(q, axis=0))) > 1e-2  # the robot moves
        print(f"domain {domain}: {int(SEND_S * RATE_HZ)} sent, {len(skeletons)} skeletons, {len(targets)} targets, "
              f"{len(q)} joint commands")
        mocap_pc.check_alive(["udp_bridge"])
        robot_pc.check_alive()
    except BaseException:
        _tails(mocap_pc, robot_pc)
        raise
    finally:
        if observer is not None:
            observer.close()
        t0 = time.monotonic()
        codes = {**mocap_pc.stop_all(), **robot_pc.stop_all()}
        stop_s = time.monotonic() - t0
    assert all(code is not None for code in codes.values()), codes
    needed = {c.name: c.stopped_by for g in (mocap_pc, robot_pc) for c in g.children.values()}
    assert all(by in ("", "SIGINT") for by in needed.values()), needed  # each ended on SIGINT (or by itself)
    assert stop_s < 10.0, stop_s


def test_profile_for_a_lan(tmp_path):
    from lwl2_ros.cli.processes import ProcessError, main

    path = tmp_path / "lan.xml"
    assert main(["two-machines-profile", "--interface", "192.168.1.20", "--peer", "192.168.1.10", "--peer",
                 "192.168.1.20", "-o", str(path)]) == 0
    white, peers, builtin = _profile_addresses(path)
    assert white == ["192.168.1.20"] and peers == ["192.168.1.20", "192.168.1.10"] and builtin == "false"
    with pytest.raises(ProcessError, match="IPv4"):
        write_two_machines_profile(tmp_path / "bad.xml", "eth0")  # an interface name, not its address
