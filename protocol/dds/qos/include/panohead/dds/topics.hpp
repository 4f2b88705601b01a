#pragma once
// The protocol's five topics (SPEC §5, protocol/README.md) on one participant, each created with
// its profile of qos.xml — defined once for the server and every C++ client. Readers and writers
// must be created with the same QoS as their topic, so each topic keeps it. Header-only: link
// panohead_dds_types (the generated panohead.h) and panohead_dds_qos.
#include <utility>

#include "panohead.h"
#include "panohead/dds/qos_profile.hpp"

namespace panohead::dds {

struct Topic {
  dds_entity_t entity = 0;
  QosPtr qos;
};

struct Topics {
  Topic request, reply, gaze, joint_state, status;
};

// `check(rc, what)` is the caller's DDS return-code check (it throws the caller's error type).
// A missing profile throws QosError.
template <class Check>
Topics create_topics(dds_entity_t participant, const QosProfiles& profiles, Check&& check) {
  auto topic = [&](const dds_topic_descriptor_t* desc, const char* name) {
    Topic t{0, to_dds_qos(profiles.profile(name))};
    t.entity = check(dds_create_topic(participant, desc, name, t.qos.get(), nullptr), "dds_create_topic");
    return t;
  };
  Topics t;
  t.request = topic(&panohead_Request_desc, panohead_TOPIC_REQUEST);
  t.reply = topic(&panohead_Reply_desc, panohead_TOPIC_REPLY);
  t.gaze = topic(&panohead_GazeStream_desc, panohead_TOPIC_GAZE_TARGET);
  t.joint_state = topic(&panohead_JointState_desc, panohead_TOPIC_JOINT_STATE);
  t.status = topic(&panohead_Status_desc, panohead_TOPIC_STATUS);
  return t;
}

}  // namespace panohead::dds
