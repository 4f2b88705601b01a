"""hil.protocol.qos against the shipped qos.xml and malformed files (twin of dds_qos_test)."""
import pytest

from hil.protocol import qos


def wrap(topic_qos: str) -> str:
    return ("<dds><qos_library name='l'><qos_profile name='p'><topic_qos>" + topic_qos +
            "</topic_qos></qos_profile></qos_library></dds>")


def test_shipped_file():
    p = qos.load_file()
    assert set(p) == {"panohead_request", "panohead_reply", "panohead_gaze_target",
                      "panohead_joint_state", "panohead_status"}
    assert p["panohead_status"].reliable and p["panohead_status"].transient_local
    g = p["panohead_gaze_target"]
    assert (g.reliable, g.depth, g.deadline_ns) == (False, 1, 500_000_000)
    assert p["panohead_request"].lease_ns == 1_000_000_000
    assert not p["panohead_joint_state"].reliable
    q = qos.to_cyclone_qos(g)
    assert "Deadline(deadline=500000000)" in repr(q)


def test_durations_and_infinity():
    p = qos.load_string(wrap(
        "<deadline><period>DURATION_INFINITY</period></deadline>"
        "<liveliness><kind>MANUAL_BY_PARTICIPANT_LIVELINESS_QOS</kind><lease_duration><sec>2</sec>"
        "<nanosec>5</nanosec></lease_duration></liveliness><history><kind>KEEP_ALL_HISTORY_QOS</kind></history>"))["p"]
    assert p.deadline_ns == qos.INFINITE_NS and p.lease_ns == 2_000_000_005
    assert p.liveliness_manual_by_participant and p.keep_all


@pytest.mark.parametrize("xml,fragment", [
    ("<dds><qos_library>", "XML error"),
    (wrap("<reliability><kind>SOMETIMES</kind></reliability>"), "not one of"),
    (wrap("<ownership><kind>EXCLUSIVE</kind></ownership>"), "unsupported policy"),
    (wrap("<history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>0</depth></history>"), "outside [1, 1000]"),
    (wrap("<history><kind>KEEP_LAST_HISTORY_QOS</kind><depth>x</depth></history>"), "not an integer"),
    (wrap("<deadline><period><sec>1</sec><nanosec>1000000000</nanosec></period></deadline>"), "nanosec"),
    (wrap("<deadline><period><minutes>1</minutes></period></deadline>"), "unknown element"),
    (wrap("<deadline><period><sec>0</sec></period></deadline>"), "must be > 0"),
    ("<dds><qos_library name='l'><qos_profile><topic_qos/></qos_profile></qos_library></dds>", "missing name"),
    ("<dds><qos_library name='l'></qos_library></dds>", "no qos_profile"),
    ("<qos/>", "root element must be <dds>"),
])
def test_rejects_malformed(xml, fragment):
    with pytest.raises(qos.QosError) as e:
        qos.load_string(xml, "t.xml")
    assert fragment in str(e.value) and "t.xml:" in str(e.value)


def test_error_names_line():
    text = "<dds>\n<qos_library name='l'>\n<qos_profile name='p'><topic_qos>\n<bogus/>\n</topic_qos></qos_profile></qos_library></dds>"
    with pytest.raises(qos.QosError, match=r"t.xml:4: <bogus>"):
        qos.load_string(text, "t.xml")
