<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile of the graph's node processes (dds.shared_memory off, the
  default; auto: the realtime option's processes): UDPv4 on the loopback interface only, no
  shared memory.

  Why: beside busy processes, a process that joins the domain over Fast DDS's shared-memory
  transport has been measured to stall the graph about 330 ms (README, Timing;
  benchmarks/join_stall.py), which trips the actuator's watchdog in a real-time graph.  With
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, rmw_fastrtps
  replaces the participant's transports with shared memory and loopback UDP, whatever
  FASTDDS_BUILTIN_TRANSPORTS or a profile say; so the process switches to SYSTEM_DEFAULT and
  this profile, which keeps what LOCALHOST means (nothing leaves the host: the loopback is the
  only interface, discovery goes to 127.0.0.1, no multicast) without the shared memory.
  Peers started with LOCALHOST or SUBNET discover these participants as usual, over UDP.

  maxInitialPeersRange: discovery announcements go to the ports of the first 32 participants
  of 127.0.0.1 (Fast DDS's default is 4, too few for a graph and its tools on one host).

  receiveBufferSize 4 MiB (the kernel's default is 208 KiB; the kernel caps it at
  net.core.rmem_max, and Fast DDS then takes the largest size it may): an 8 MB request sent to
  a node (the attack campaign's huge_parameter_array) arrives as about 130 datagrams of 64 KB
  at once, and with the default buffer the kernel dropped 119-1082 datagrams in each of four
  runs of that case (its UDP RcvbufErrors), among them other writers' samples to the same
  port, which wait for a repair; with 4 MiB, 12-298 in each of three.

  heartbeatPeriod of every writer 0.1 s (Fast DDS's default is 3 s): a reliable reader that
  lost a datagram (a busy recorder's full socket buffer) asks for it again when the writer's
  next heartbeat comes; with the default that repair took up to 3 s, longer than a lock-step
  run's last second, and the writers at exit (which wait for their readers' acknowledgements,
  throttle_nodes.process.wait_for_acks) went with the tail of the run.  Ten heartbeats a
  second of each writer are a few hundred small datagrams a second for the whole graph.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      <maxInitialPeersRange>32</maxInitialPeersRange>
      <receiveBufferSize>4194304</receiveBufferSize>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="throttle_loopback_udp" is_default_profile="true">
    <rtps>
      <builtin>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports><transport_id>loopback_udp</transport_id></userTransports>
    </rtps>
  </participant>
  <data_writer profile_name="throttle_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
