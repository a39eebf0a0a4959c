<?xml version="1.0" encoding="UTF-8"?>
<!-- Meridian QoS classes (docs/architecture.md "Topics and QoS"). Every reader and writer takes its QoS from one of these
     profiles by name; no QoS is set in code, so a writer and its readers cannot disagree. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <!-- Between participants of one process (the console's and the recorder's, tests' beside each other),
       only user samples take the in-process shortcut; discovery and liveliness go through the transport.
       With the built-in traffic in process too, Fast DDS 2.9.1 now and then deadlocked two participants of
       one process on the liveliness protocol's lock, and their teardown then never ended (a clean-clone CI
       run: Station.AnAntennasSamplesStayWithinItsPartition; one in 30 runs by hand). -->
  <library_settings>
    <intraprocess_delivery>USER_DATA_ONLY</intraprocess_delivery>
  </library_settings>
  <profiles>
    <!-- UDPv4 only. Fast DDS's shared-memory transport keeps the segments of a process that was killed
         (SIGKILL) and a restarted process can reuse its port while peers still write to the dead
         segment: a restarted gateway then never hears the servo's drive. UDP on loopback costs a few
         tens of microseconds a hop (bench/results). -->
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>meridian_udp</transport_id>
        <type>UDPv4</type>
        <!-- Socket buffers above Linux's 208 KiB default (4 MiB is net.core.rmem_max's default): a station
             starting at once, with DDS Security's handshakes, overflowed the default receive buffer, and
             Fast DDS 2.9.1 does not always recover a lost security token (an endpoint pair never matches). -->
        <sendBufferSize>1048576</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="meridian_participant">
      <rtps>
        <name>meridian</name>
        <userTransports>
          <transport_id>meridian_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <!-- A participant that stops announcing itself (its process killed) is dropped after 5 s instead
             of Fast DDS's default 20 s. With Fast DDS 2.9.1 this lease, not the writers' 2 s liveliness below,
             tells a reader that a killed process's writer is gone (Fast-DDS issue 4373). -->
        <builtin>
          <discovery_config>
            <leaseDuration><sec>5</sec><nanosec>0</nanosec></leaseDuration>
            <leaseAnnouncement><sec>1</sec><nanosec>0</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <!-- Every profile sets its resource limits: Fast DDS's default allows 10 instances per reader and writer,
         and keyed topics have more (a ServiceState per process and host, an alarm record per code): the
         11th instance would be refused or dropped without a word. -->
    <!-- Encoder, axis command, drive, receiver, track error, correction: reliable, volatile, keep-last 1, deadline 3 servo periods (150 ms at 20 Hz), automatic liveliness with a 2 s lease. -->
    <data_writer profile_name="control">
      <!-- Lost samples are repaired within a tenth of a second, not the default 3 s heartbeat. -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>1024</max_instances><max_samples_per_instance>1</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>150000000</nanosec></period></deadline>
        <!-- A writer that stops (its process killed or frozen) is not alive after 2 s (with Fast DDS 2.9.1,
             once its participant's 5 s lease ends, above): a lockstep reader waits for a live peer's
             sample and stops waiting for a dead one. -->
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
    </data_writer>
    <data_reader profile_name="control">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>1024</max_instances><max_samples_per_instance>1</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>150000000</nanosec></period></deadline>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
    </data_reader>
    <!-- Servo status, health, loop statistics: best-effort, volatile, keep-last 1, automatic liveliness with a 2 s lease (readers keep the default, so any reader matches). -->
    <data_writer profile_name="telemetry">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>1024</max_instances><max_samples_per_instance>1</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>AUTOMATIC</kind>
          <lease_duration><sec>2</sec><nanosec>0</nanosec></lease_duration>
          <announcement_period><sec>0</sec><nanosec>500000000</nanosec></announcement_period>
        </liveliness>
      </qos>
    </data_writer>
    <data_reader profile_name="telemetry">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>1024</max_instances><max_samples_per_instance>1</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
    <!-- Predict tables, service state, active target, alarms, reports, config applied: reliable, transient-local, keep-last 1 per key. -->
    <data_writer profile_name="state">
      <!-- Lost samples are repaired within a tenth of a second, not the default 3 s heartbeat. -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>1024</max_instances><max_samples_per_instance>1</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="state">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos><max_samples>1024</max_samples><max_instances>1024</max_instances><max_samples_per_instance>1</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
    <!-- Operator and service commands and their acks: reliable, volatile, keep-last 32; never replayed to a late joiner. -->
    <data_writer profile_name="command">
      <!-- Lost samples are repaired within a tenth of a second, not the default 3 s heartbeat. -->
      <times><heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod></times>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos><max_samples>8192</max_samples><max_instances>256</max_instances><max_samples_per_instance>32</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="command">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos><max_samples>8192</max_samples><max_instances>256</max_instances><max_samples_per_instance>32</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
    <!-- Recorders (scenario runner, loggers): readers only, with a deep history so that no sample of a
         lockstep run is overwritten before it is taken. Reliability matches the class recorded. -->
    <data_reader profile_name="record_control">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4096</depth></historyQos>
        <resourceLimitsQos><max_samples>262144</max_samples><max_instances>64</max_instances><max_samples_per_instance>4096</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
    <data_reader profile_name="record_telemetry">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>4096</depth></historyQos>
        <resourceLimitsQos><max_samples>262144</max_samples><max_instances>64</max_instances><max_samples_per_instance>4096</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
    <!-- The recorder's state and command readers: every sample until taken (a burst of alarm raises and
         clears, a command and its acks), reliability and durability as the class's. -->
    <data_reader profile_name="record_state">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>256</depth></historyQos>
        <resourceLimitsQos><max_samples>262144</max_samples><max_instances>1024</max_instances><max_samples_per_instance>256</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
    <data_reader profile_name="record_command">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1024</depth></historyQos>
        <resourceLimitsQos><max_samples>65536</max_samples><max_instances>64</max_instances><max_samples_per_instance>1024</max_samples_per_instance><allocated_samples>64</allocated_samples></resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
  </profiles>
</dds>
