<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile for a chain split over two machines on one LAN: the mocap PC (the bridge) and the robot PC
  (retargeter, planner, guard, simulator or driver). Load it on both with FASTRTPS_DEFAULT_PROFILES_FILE (and
  FASTDDS_DEFAULT_PROFILES_FILE), ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET, the same ROS_DOMAIN_ID.

  As shipped it is pointed at 127.0.0.1 (both "machines" on this one: the test). For a LAN, write each machine's
  copy with `lwl2_ros.cli.processes.write_two_machines_profile` (its command line: docs/reference.md, "Two
  machines: mocap PC and robot PC"), which replaces the addresses marked below:

  - one UDPv4 transport whose interface whitelist is this PC's address on the LAN, and no builtin transports:
    DDS never goes out of another interface (Wi-Fi, docker, VPN), and no shared memory (SHM only works within one
    host; off, every process of both PCs speaks the same UDP transport);
  - discovery by unicast to the initial peers: every PC of the chain, this one included, so it works on networks
    that drop multicast; multicast discovery stays on where the network carries it. maxInitialPeersRange: the
    participant ids probed on each peer (one per node process; the default of 4 misses the later ones).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>lwl2_lan_udpv4</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>  <!-- this PC's address on the LAN -->
      </interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>

  <participant profile_name="lwl2_two_machines_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>lwl2_lan_udpv4</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <initialPeersList>  <!-- every PC of the chain: the mocap PC and the robot PC -->
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
