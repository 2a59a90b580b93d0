<?xml version="1.0" encoding="UTF-8" ?>
<!-- DDS on this host only (merging_ros.dds_environment): UDP on 127.0.0.1, no shared memory, no multicast;
     discovery by unicast to 127.0.0.1, to the ports of participant ids 0-63 of the domain. Socket buffers of 4 MB
     (the kernel caps them at net.core.rmem_max / wmem_max): with the default 208 kB a burst overflowed a slow
     reader's buffer on loopback (UDP RcvbufErrors), and a reliable stream then waited for its repair. -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
        <maxInitialPeersRange>64</maxInitialPeersRange>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="merging_loopback" is_default_profile="true">
      <rtps>
        <userTransports><transport_id>udp_loopback</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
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
