<?xml version="1.0" encoding="UTF-8"?>
<!-- The discovery server for discovery_client.xml, restricted like its clients to one network interface.
     Fill in the placeholders and start it (fastdds discovery runs fast-discovery-server with the same flags):
       sed -e s/@KART_INTERFACE_ADDRESS@/ADDRESS/g -e s/@KART_DISCOVERY_SERVER_PORT@/11811/g \
           profiles/dds/discovery_server.xml > /tmp/kart_discovery_server.xml
       fastdds discovery -x /tmp/kart_discovery_server.xml
     Why not plain `fastdds discovery -i 0 -l ADDRESS -p PORT`: with its default transports (UDP on every interface)
     the server takes a client on its own host for a local one and answers it on 127.0.0.1, where a client bound to
     the interface's address does not listen; such clients never discover anything (clients on other hosts do). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>kart_udp</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>@KART_INTERFACE_ADDRESS@</address></interfaceWhiteList>
        <maxMessageSize>65500</maxMessageSize>
        <TTL>1</TTL>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="kart_discovery_server" is_default_profile="true">
      <rtps>
        <!-- The prefix discovery_client.xml names: the one fastdds discovery uses for server id 0. -->
        <prefix>44.53.00.5f.45.50.52.4f.53.49.4d.41</prefix>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
            <leaseDuration><sec>2</sec><nanosec>0</nanosec></leaseDuration>
            <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4><address>@KART_INTERFACE_ADDRESS@</address><port>@KART_DISCOVERY_SERVER_PORT@</port></udpv4></locator>
          </metatrafficUnicastLocatorList>
        </builtin>
        <userTransports><transport_id>kart_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
