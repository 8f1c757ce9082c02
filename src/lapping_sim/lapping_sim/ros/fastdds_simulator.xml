<?xml version="1.0" encoding="UTF-8" ?>
<!--
  The simulator's Fast DDS participant: Fast DDS's own default transports (shared memory,
  then UDPv4), but a 32 MiB shared-memory segment instead of the default 512 KiB.

  Why: a chunk's messages outgrow 512 KiB from about 20x real time (lapping/deflection is
  16 bytes a sample), and a message larger than the segment leaves shared memory for UDP
  on the loopback in 64 KiB fragments. Reliable delivery of those stalled under load and
  then overflowed the 100-deep history: sequence gaps at 40x to 60x after a minute or so
  (docs/reference.md, "simulator"). With this segment a chunk of up to about two million
  samples (20 s simulated at 100 kHz) stays in shared memory.

  The simulator uses this file only when the environment names no Fast DDS configuration
  of its own (FASTDDS_DEFAULT_PROFILES_FILE, FASTRTPS_DEFAULT_PROFILES_FILE,
  FASTDDS_BUILTIN_TRANSPORTS) and the RMW is Fast DDS (lapping_sim/ros/dds_profile.py).
  Discovery is configured by the RMW as usual (ROS_AUTOMATIC_DISCOVERY_RANGE and
  ROS_STATIC_PEERS still apply).
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>lapping_shm</transport_id>
        <type>SHM</type>
        <segment_size>33554432</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>lapping_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="lapping_simulator" is_default_profile="true">
      <rtps>
        <useBuiltinTransports>false</useBuiltinTransports>
        <userTransports>
          <transport_id>lapping_shm</transport_id>
          <transport_id>lapping_udp</transport_id>
        </userTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
