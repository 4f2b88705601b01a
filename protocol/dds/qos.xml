<?xml version="1.0" encoding="UTF-8"?>
<!-- panohead DDS QoS: the ONE place QoS is defined (issue #3, SPEC §5).
     Subset of OMG DDS-XML: one qos_profile per topic (profile name = topic name from panohead.idl);
     its topic_qos applies to the topic, every writer and every reader of it. Supported policies:
       reliability (kind: RELIABLE_RELIABILITY_QOS | BEST_EFFORT_RELIABILITY_QOS, max_blocking_time)
       durability  (kind: VOLATILE_DURABILITY_QOS | TRANSIENT_LOCAL_DURABILITY_QOS)
       history     (kind: KEEP_LAST_HISTORY_QOS | KEEP_ALL_HISTORY_QOS, depth 1..1000)
       deadline    (period)
       liveliness  (kind: AUTOMATIC_LIVELINESS_QOS | MANUAL_BY_PARTICIPANT_LIVELINESS_QOS, lease_duration)
     Durations: <sec>, <nanosec> (0..999999999), or DURATION_INFINITY as the element text.
     Loaders: C++ panohead::dds::QosProfiles (tinyxml2), Python hil.protocol.qos; both reject
     unknown elements and values, naming file, line and element. -->
<dds xmlns="http://www.omg.org/spec/DDS-XML">
  <qos_library name="panohead">

    <!-- Requests: nothing may be lost; history per client (keyed), liveliness = client watchdog
         (SPEC §7: client liveliness lease 1 s; owner lost -> neck decelerates to hold). -->
    <qos_profile name="panohead_request">
      <topic_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>16</depth></history>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration></liveliness>
      </topic_qos>
    </qos_profile>

    <qos_profile name="panohead_reply">
      <topic_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time></reliability>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>16</depth></history>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration></liveliness>
      </topic_qos>
    </qos_profile>

    <!-- Frame-rate gaze targets: only the newest matters; deadline 500 ms (SPEC §7) -> hold. -->
    <qos_profile name="panohead_gaze_target">
      <topic_qos>
        <reliability><kind>BEST_EFFORT_RELIABILITY_QOS</kind></reliability>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <deadline><period><sec>0</sec><nanosec>500000000</nanosec></period></deadline>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration></liveliness>
      </topic_qos>
    </qos_profile>

    <!-- >= 100 Hz joint state: best effort, newest only; liveliness = server watchdog for clients. -->
    <qos_profile name="panohead_joint_state">
      <topic_qos>
        <reliability><kind>BEST_EFFORT_RELIABILITY_QOS</kind></reliability>
        <durability><kind>VOLATILE_DURABILITY_QOS</kind></durability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration></liveliness>
      </topic_qos>
    </qos_profile>

    <!-- Status: reliable + transient local so a late joiner gets the current status at once. -->
    <qos_profile name="panohead_status">
      <topic_qos>
        <reliability><kind>RELIABLE_RELIABILITY_QOS</kind><max_blocking_time><sec>0</sec><nanosec>100000000</nanosec></max_blocking_time></reliability>
        <durability><kind>TRANSIENT_LOCAL_DURABILITY_QOS</kind></durability>
        <history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>1</depth></history>
        <liveliness><kind>AUTOMATIC_LIVELINESS_QOS</kind><lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration></liveliness>
      </topic_qos>
    </qos_profile>

  </qos_library>
</dds>
