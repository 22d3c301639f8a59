<?xml version="1.0" encoding="UTF-8"?>
<!-- Single host with DDS Security (Fast DDS built-in plugins): every participant authenticates with its own
     certificate (PKI-DH), may join the domain and use a topic only as its signed permissions allow (Access-Permissions,
     signed governance), and RTPS messages are protected (AES-GCM-GMAC). The files come from scripts/make-security
     DIR; pass that folder to kart with the option dds-security DIR (kart up passes it on). Each participant's
     identity is its role (driver, perception, planner, sim; tools for kart request, topic and view), or the option
     dds-identity NAME.
     Transports as in single_host.xml: our own shared-memory transport with a 16 MiB segment plus UDPv4 restricted
     to 127.0.0.1, built-in transports off.
     Data-sharing is OFF here: Fast DDS 2.9 refuses data-sharing for any endpoint whose messages security protects
     (with RTPS protection on, that is every endpoint: create_datawriter fails with data-sharing ON), because a
     data-sharing reader reads the writer's history in shared memory, outside the crypto plugin. The large topics
     therefore travel, encrypted, through the shared-memory transport.
     Placeholders @NAME@ are filled in by the kart program before loading (see README "DDS profiles"). -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>kart_shm</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
        <port_queue_capacity>512</port_queue_capacity>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>kart_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
        <sendBufferSize>4194304</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
        <maxMessageSize>65500</maxMessageSize>
        <non_blocking_send>true</non_blocking_send>
        <TTL>0</TTL>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="kart_participant" is_default_profile="true">
      <domainId>@KART_DOMAIN_ID@</domainId>
      <rtps>
        <builtin>
          <discovery_config>
          <leaseDuration><sec>2</sec><nanosec>0</nanosec></leaseDuration>
          <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
        <userTransports>
          <transport_id>kart_shm</transport_id>
          <transport_id>kart_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <propertiesPolicy>
          <properties>
            <!-- Authentication: this participant's certificate and key, signed by the identity CA. -->
            <property><name>dds.sec.auth.plugin</name><value>builtin.PKI-DH</value></property>
            <property>
              <name>dds.sec.auth.builtin.PKI-DH.identity_ca</name>
              <value>file://@KART_SECURITY_DIR@/identity_ca.pem</value>
            </property>
            <property>
              <name>dds.sec.auth.builtin.PKI-DH.identity_certificate</name>
              <value>file://@KART_SECURITY_DIR@/@KART_IDENTITY@/cert.pem</value>
            </property>
            <property>
              <name>dds.sec.auth.builtin.PKI-DH.private_key</name>
              <value>file://@KART_SECURITY_DIR@/@KART_IDENTITY@/key.pem</value>
            </property>
            <!-- Access control: the domain's governance and this identity's permissions, signed by the permissions CA. -->
            <property><name>dds.sec.access.plugin</name><value>builtin.Access-Permissions</value></property>
            <property>
              <name>dds.sec.access.builtin.Access-Permissions.permissions_ca</name>
              <value>file://@KART_SECURITY_DIR@/permissions_ca.pem</value>
            </property>
            <property>
              <name>dds.sec.access.builtin.Access-Permissions.governance</name>
              <value>file://@KART_SECURITY_DIR@/governance.p7s</value>
            </property>
            <property>
              <name>dds.sec.access.builtin.Access-Permissions.permissions</name>
              <value>file://@KART_SECURITY_DIR@/@KART_IDENTITY@/permissions.p7s</value>
            </property>
            <!-- Cryptography: what the governance asks to protect is signed or encrypted with AES-GCM. -->
            <property><name>dds.sec.crypto.plugin</name><value>builtin.AES-GCM-GMAC</value></property>
          </properties>
        </propertiesPolicy>
      </rtps>
    </participant>
    <!-- Sensor data: best effort, keep last 1, never block the writer. No data-sharing under security. -->
    <data_writer profile_name="sensor_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2</max_samples><max_instances>1</max_instances><max_samples_per_instance>2</max_samples_per_instance>
          <allocated_samples>2</allocated_samples><extra_samples>1</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="sensor_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2</max_samples><max_instances>1</max_instances><max_samples_per_instance>2</max_samples_per_instance>
          <allocated_samples>2</allocated_samples><extra_samples>1</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <!-- Large sensor topics (point cloud, cost grid): the secure variant. Data-sharing OFF (see the top of this
         file); the samples go through the 16 MiB shared-memory transport, protected by the crypto plugin. -->
    <data_writer profile_name="large_sensor_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2</max_samples><max_instances>1</max_instances><max_samples_per_instance>2</max_samples_per_instance>
          <allocated_samples>2</allocated_samples><extra_samples>2</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="large_sensor_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2</max_samples><max_instances>1</max_instances><max_samples_per_instance>2</max_samples_per_instance>
          <allocated_samples>2</allocated_samples><extra_samples>1</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <!-- Commands: reliable, keep last 1, with a deadline (the watchdog itself is an application timer). -->
    <data_writer profile_name="command_writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>5000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <deadline><period><sec>0</sec><nanosec>150000000</nanosec></period></deadline>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <!-- Depth 8, not 1: with one slot, a sample from any other writer on the topic (a replay, a stray tool)
         replaces the planner's before the driver takes it, and the watchdog trips for want of a valid command.
         The driver takes every sample in order; its age and sequence checks drop the ones it must not use. -->
    <data_reader profile_name="command_reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>200000000</nanosec></period></deadline>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <!-- Requests to the driver (stop, re-arm): sporadic, so reliable without a deadline. -->
    <data_writer profile_name="request_writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
      <qos>
        <reliability><kind>RELIABLE</kind><max_blocking_time><sec>0</sec><nanosec>5000000</nanosec></max_blocking_time></reliability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="request_reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>4</depth></historyQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability></qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <!-- State and debugging topics (vehicle state, path, goal): best effort, keep last 1, small. -->
    <data_writer profile_name="state_writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="state_reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos><reliability><kind>BEST_EFFORT</kind></reliability></qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <!-- Viewers (kart view): best effort whatever the writer offers (a best-effort reader matches reliable writers
         too, and never makes a writer wait or resend), volatile, keep last 1, no deadline. Data-sharing OFF, as
         everywhere under security. A viewer needs an identity allowed to subscribe (tools, its default). -->
    <data_reader profile_name="viewer_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>2</max_samples><max_instances>1</max_instances><max_samples_per_instance>2</max_samples_per_instance>
          <allocated_samples>2</allocated_samples><extra_samples>1</extra_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <data_sharing><kind>OFF</kind></data_sharing>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
