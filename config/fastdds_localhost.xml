<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS 2.14 profile of vload_ros: every socket on the loopback interface.

  Selected by FASTRTPS_DEFAULT_PROFILES_FILE together with ROS_AUTOMATIC_DISCOVERY_RANGE=
  SYSTEM_DEFAULT (env.sh, make, the tests and the launch files set both). With LOCALHOST,
  rmw_fastrtps adds its own UDPv4 transport for every interface next to this one.

  - Transports: shared memory and UDPv4 on 127.0.0.1 only; the builtin ones are replaced.
  - Discovery: unicast to 127.0.0.1, participant ports 0..31 of the domain; no multicast.
    Every participant announces itself every 0.25 s (Fast DDS default: 3 s). A new node learns
    of a running one only from that one's next announcement: with 3 s, its first message came
    up to 3 s late (BENCHMARKS.md, start-up).
  - User data: unicast locators on 127.0.0.1.
  Not confined: the shared-memory segments in /dev/shm, readable by this machine's users.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>vload_loopback_udpv4</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
        <maxInitialPeersRange>32</maxInitialPeersRange>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>vload_shm</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="vload_loopback" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>vload_shm</transport_id>
          <transport_id>vload_loopback_udpv4</transport_id>
        </userTransports>
        <defaultUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </defaultUnicastLocatorList>
        <builtin>
          <discovery_config>
            <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
          </discovery_config>
          <!-- A unicast list and no multicast list: Fast DDS adds no multicast locator. -->
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
          </initialPeersList>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
