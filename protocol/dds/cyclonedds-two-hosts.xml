<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS config: vision_pc and neck_controller on two boards joined by one Ethernet link.
     Use: PANOHEAD_DDS_IFACE=eth0 PANOHEAD_DDS_PEER=<other board's address> \
          CYCLONEDDS_URI=file://$PWD/protocol/dds/cyclonedds-two-hosts.xml
     The interface is pinned (no accidental Wi-Fi/docker interface); discovery is unicast to the
     peer (works without multicast routing, and also with it); the SPDP interval is short so a
     rebooted board is found again within a second. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="${PANOHEAD_DDS_IFACE:-eth0}"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers><Peer address="${PANOHEAD_DDS_PEER:-127.0.0.1}"/></Peers>
      <SPDPInterval>1s</SPDPInterval>
    </Discovery>
  </Domain>
</CycloneDDS>
