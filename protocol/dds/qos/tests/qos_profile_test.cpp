// The QoS loader against the real protocol/dds/qos.xml and against malformed files.
#include <gtest/gtest.h>

#include "panohead/dds/qos_profile.hpp"

using panohead::dds::QosError;
using panohead::dds::QosProfiles;

namespace {

std::string wrap(const std::string& topic_qos) {
  return "<dds><qos_library name='l'><qos_profile name='p'><topic_qos>" + topic_qos +
         "</topic_qos></qos_profile></qos_library></dds>";
}

TEST(QosProfiles, ShippedFileHasEveryTopicWithSpecQos) {
  const auto q = QosProfiles::from_file(panohead::dds::default_qos_file());
  const auto& status = q.profile("panohead_status");
  EXPECT_TRUE(status.reliable);
  EXPECT_TRUE(status.transient_local);
  const auto& gaze = q.profile("panohead_gaze_target");
  EXPECT_FALSE(gaze.reliable);
  EXPECT_EQ(gaze.depth, 1);
  EXPECT_EQ(gaze.deadline_ns, 500'000'000);
  const auto& js = q.profile("panohead_joint_state");
  EXPECT_FALSE(js.reliable);
  EXPECT_EQ(q.profile("panohead_request").lease_ns, 1'000'000'000);
  EXPECT_TRUE(q.profile("panohead_reply").reliable);
  EXPECT_EQ(q.all().size(), 5u);
  EXPECT_THROW(q.profile("nope"), QosError);
  // Builds a Cyclone QoS and reads the deadline back.
  auto dq = panohead::dds::to_dds_qos(gaze);
  dds_duration_t deadline = 0;
  ASSERT_TRUE(dds_qget_deadline(dq.get(), &deadline));
  EXPECT_EQ(deadline, 500'000'000);
}

TEST(QosProfiles, DurationsAndInfinity) {
  const auto q = QosProfiles::from_string(wrap(
      "<deadline><period>DURATION_INFINITY</period></deadline>"
      "<liveliness><kind>MANUAL_BY_PARTICIPANT_LIVELINESS_QOS</kind><lease_duration><sec>2</sec><nanosec>5</nanosec></lease_duration></liveliness>"
      "<history><kind>KEEP_ALL_HISTORY_QOS</kind></history>"));
  const auto& p = q.profile("p");
  EXPECT_EQ(p.deadline_ns, panohead::dds::kInfinite_ns);
  EXPECT_EQ(p.lease_ns, 2'000'000'005);
  EXPECT_TRUE(p.liveliness_manual_by_participant);
  EXPECT_TRUE(p.keep_all);
}

void expect_error(const std::string& xml, const std::string& fragment) {
  try {
    QosProfiles::from_string(xml, "t.xml");
    ADD_FAILURE() << "accepted: " << xml;
  } catch (const QosError& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("t.xml:"), std::string::npos) << e.what();
  }
}

TEST(QosProfiles, RejectsMalformed) {
  expect_error("<dds><qos_library>", "XML error");
  expect_error(wrap("<reliability><kind>SOMETIMES</kind></reliability>"), "not one of");
  expect_error(wrap("<ownership><kind>EXCLUSIVE</kind></ownership>"), "unsupported policy");
  expect_error(wrap("<history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>0</depth></history>"), "outside [1, 1000]");
  expect_error(wrap("<history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>x</depth></history>"), "not an integer");
  expect_error(wrap("<deadline><period><sec>1</sec><nanosec>1000000000</nanosec></period></deadline>"), "nanosec");
  expect_error(wrap("<deadline><period><minutes>1</minutes></period></deadline>"), "unknown element");
  expect_error(wrap("<deadline><period><sec>0</sec></period></deadline>"), "must be > 0");
  expect_error("<dds><qos_library name='l'><qos_profile><topic_qos/></qos_profile></qos_library></dds>", "missing name");
  expect_error("<dds><qos_library name='l'></qos_library></dds>", "no qos_profile");
  expect_error("<qos/>", "root element must be <dds>");
}

}  // namespace
