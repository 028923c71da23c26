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
     Heartbeats every 50 ms let writers drop acknowledged samples promptly. Every profile allows
     64 instances: vehicle_id is every topic's key, so a topic has an instance per vehicle (and
     per service, for the acks and hellos), and a run has up to 64 vehicles. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- UDPv4 only. The shared-memory transport is as fast here, but a process killed with
         SIGKILL leaves its shared-memory port behind, and a service restarted in its place could
         stay unmatched for good: a restartable service matters more than the last microsecond. -->
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>uav_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>uav_shm</transport_id>
        <type>SHM</type>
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
        <userTransports><transport_id>uav_shm</transport_id><transport_id>uav_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec></leaseDuration>
            <leaseAnnouncement><sec>1</sec></leaseAnnouncement>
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
          <max_instances>16</max_instances>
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
