<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS profile that keeps all lwl2_ros DDS traffic on the loopback interface (tests, `lwl2 puppeteer`,
  `lwl2 bench pipeline`). Load it with FASTRTPS_DEFAULT_PROFILES_FILE=<this file> (Fast DDS 2.x, ROS 2 Jazzy)
  and pick a ROS_DOMAIN_ID of your own so parallel runs do not see each other.

  - one UDPv4 transport whose interface whitelist is 127.0.0.1, and no builtin transports (no SHM, no
    other interfaces), so nothing leaves the machine;
  - discovery by unicast to the initial peer 127.0.0.1; maxInitialPeersRange covers enough participant ids
    for a dozen node processes on one host (the default of 4 would miss later participants).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>lwl2_loopback_udpv4</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList>
        <address>127.0.0.1</address>
      </interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>

  <participant profile_name="lwl2_loopback_participant" is_default_profile="true">
    <rtps>
      <userTransports>
        <transport_id>lwl2_loopback_udpv4</transport_id>
      </userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
      <builtin>
        <initialPeersList>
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
