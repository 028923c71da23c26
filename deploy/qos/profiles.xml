<?xml version="1.0" encoding="UTF-8" ?>
<!-- uav-follow QoS, named by role (docs/ARCHITECTURE.md, "Topics and QoS"). Call sites name a profile, never numbers.
       control   : the lockstep/realtime data path. Reliable; writers keep all (bounded) so the
                   recorder loses nothing, readers keep the last 64.
       latched   : world/octomap, target/path. Reliable, transient-local, keep-last 1: a late
                   joiner (a restarted service, the recorder) still gets the map and the path.
       telemetry : debug topics. Same as control; kept separate so it can be relaxed alone.
       record    : the recorder's readers. Reliable, keep-all: nothing lost (record_handshake:
                   the same, transient-local, for the acks; record_latched for the latched ones).
       watched   : in realtime runs, target/state, sensors/proximity, avoidance/command and
                   control/motors: control plus a deadline (100 ms: ten ticks at 100 Hz) and
                   MANUAL_BY_TOPIC liveliness (lease 500 ms; every write asserts it, so a hung
                   loop is caught, not only a dead process). The readers report a missed
                   deadline, a lost writer and incompatible QoS in their logs; the controller's
                   failsafe acts on the age of the newest sample.
       lifecycle : sim/hello, each service's ports and, at the end, its counts. Reliable,
                   transient-local, keep-last 2 per service (hello and done) for late joiners.
       view      : a passive viewer's readers: best effort, so no writer ever waits for it.
       handshake : sim/ack/ROLE, the lockstep answers. Transient-local: a volatile reader that
                   matches a writer after it wrote skips what was written before, and the readiness
                   answer is written exactly then; keep-last 1000 per service so the recorder gets
                   all.
       control_hosts, watched_hosts, telemetry_hosts : the same, for a participant over hosts
                   (ROS_DISCOVERY_SERVER set), but for the repairs (below).
     Heartbeats every 50 ms let writers drop acknowledged samples promptly. Every profile allows
     64 instances: vehicle_id is every topic's key, so a topic has an instance per vehicle (and
     per service, for the acks and hellos), and a run has up to 64 vehicles.
     Over hosts, the writers of control, watched and telemetry send one every 10 ms (a tick at
     100 Hz) while a reader has not acknowledged everything and answer a negative
     acknowledgement at once, and their readers answer a heartbeat at once (Fast DDS's
     defaults: 3 s, 5 ms, 5 ms). A reliable reader delivers in order, so a lost sample holds back
     every later one until it is repaired: over a link losing 10 % of the packets each way, the
     50 ms heartbeat left the command the rotors held up to 0.28-0.32 s old (99th percentile
     0.19 s), enough to set the attitude loop ringing until the vehicle flipped (one realtime
     scenario 3 run of two crashed); with 10 ms it is at most 0.05-0.06 s old (99th percentile
     0.04 s; without loss 0.02 s), for twice the packets on the link (20 ms: at most 0.10-0.11 s;
     5 ms: 0.04-0.05 s for three times the packets). On one host nothing is lost, and with DDS
     Security every heartbeat and acknowledgement is signed: the 10 ms heartbeat there took the
     secure realtime flight of the security test from 0.03 s to 0.7 s of largest command gap on
     two cores. Lockstep results depend on none of it. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- UDPv4 only. The shared-memory transport is a little faster here, but a process killed
         with SIGKILL leaves its shared-memory port behind, and a service restarted in its place
         could stay unmatched for good; and a starved reader can lose its writers for good (the
         lockstep profile, below): robust runs matter more than the last microsecond. -->
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>uav_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>

    <participant profile_name="uav_participant">
      <rtps>
        <userTransports><transport_id>uav_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <participant profile_name="uav_participant_lockstep">
      <rtps>
        <!-- UDPv4 too, not shared memory: with the recorder stopped twice for 2 s on loaded
             cores (integration_stress), Fast DDS 2.9.1's shared-memory transport lost the
             recorder for the rest of the run in 2 of 5 runs (four writers' samples stopped
             coming, the others' kept coming); over UDPv4 none of 4 did, and scenario 3 in
             separate processes ran about 6 % slower (8.0x against 8.5x real time). -->
        <userTransports><transport_id>uav_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- Over hosts (ROS_DISCOVERY_SERVER set; docs/ARCHITECTURE.md, "Many hosts"), in both modes:
         UDPv4 only, as shared memory cannot cross hosts (and /dev/shm is shared by network
         namespaces on one machine); discovery SIMPLE, which Fast DDS turns into a client of the
         servers ROS_DISCOVERY_SERVER names, and a unicast metatraffic locator (any address,
         default port) instead of the default multicast one: the servers carry discovery, and
         no multicast is sent or listened to (with the default locators such a client still
         joins 239.255.0.1). A client that has not heard its server yet asks again every 20 ms
         (Fast DDS: 450 ms), and the server retries what a client has not acknowledged as often:
         a realtime service restarted over hosts then commands the rotors again within 0.3-0.4 s,
         inside the motor timeout (0.5 s; with 450 ms, 1.3 s, and the vehicle fell). -->
    <participant profile_name="uav_participant_hosts">
      <rtps>
        <userTransports><transport_id>uav_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SIMPLE</discoveryProtocol>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <clientAnnouncementPeriod><sec>0</sec><nanosec>20000000</nanosec></clientAnnouncementPeriod>
          </discovery_config>
          <metatrafficUnicastLocatorList>
            <locator><udpv4/></locator>
          </metatrafficUnicastLocatorList>
        </builtin>
      </rtps>
    </participant>

    <!-- The discovery server of a run over hosts (deploy/run.sh starts it on the first host as
         `fastdds discovery -i 0 -l ADDRESS -p PORT -x uav_discovery_server@THIS_FILE`; the command
         line sets its id and listening locator): UDPv4 only, so it leaves nothing in /dev/shm;
         it retries every 20 ms, as its clients do. -->
    <participant profile_name="uav_discovery_server">
      <rtps>
        <userTransports><transport_id>uav_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <discoveryProtocol>SERVER</discoveryProtocol>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
            <clientAnnouncementPeriod><sec>0</sec><nanosec>20000000</nanosec></clientAnnouncementPeriod>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <data_writer profile_name="control">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>1280000</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>20000</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>5</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="control">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="watched">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>1280000</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>20000</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>5</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration>
        </liveliness>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="watched">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration>
        </liveliness>
      </qos>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="telemetry">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>1280000</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>20000</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>5</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="telemetry">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
      </qos>
    </data_reader>

    <!-- The same, for the writers and readers of a participant over hosts (uav_participant_hosts;
         dds::Participant::writer_profile): repairs tuned for a link that loses packets. -->
    <data_writer profile_name="control_hosts">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>1280000</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>20000</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>5</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="control_hosts">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <data_writer profile_name="watched_hosts">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>1280000</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>20000</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>5</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration>
        </liveliness>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="watched_hosts">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <deadline><period><sec>0</sec><nanosec>100000000</nanosec></period></deadline>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>0</sec><nanosec>500000000</nanosec></lease_duration>
        </liveliness>
      </qos>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_reader>
    <data_writer profile_name="telemetry_hosts">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>1280000</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>20000</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability>
          <kind>RELIABLE</kind>
          <max_blocking_time><sec>5</sec></max_blocking_time>
        </reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>10000000</nanosec></heartbeatPeriod>
        <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
      </times>
      <historyMemoryPolicy>PREALLOCATED_WITH_REALLOC</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="telemetry_hosts">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
      </qos>
      <times>
        <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
      </times>
    </data_reader>

    <data_writer profile_name="latched">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>ASYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_writer>
    <data_reader profile_name="latched">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>

    <data_writer profile_name="handshake">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1000</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64000</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1000</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="handshake">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>64</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>4096</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>64</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>

    <data_writer profile_name="lifecycle">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>2</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>128</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>2</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
        <publishMode><kind>SYNCHRONOUS</kind></publishMode>
      </qos>
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_reader profile_name="lifecycle">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>8</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>512</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>8</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
    <data_reader profile_name="view">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>16</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1024</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>16</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>
    <data_reader profile_name="record">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>1280000</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>20000</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>
    <data_reader profile_name="record_handshake">
      <topic>
        <historyQos><kind>KEEP_ALL</kind></historyQos>
        <resourceLimitsQos>
          <max_samples>1280000</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>10000</max_samples_per_instance>
          <allocated_samples>64</allocated_samples>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>
    <data_reader profile_name="record_latched">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>64</max_samples>
          <max_instances>64</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC_REUSABLE</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
