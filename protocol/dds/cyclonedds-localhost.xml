<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS config: everything on one host (vision_pc and neck_controller on one board, tests).
     Use: CYCLONEDDS_URI=file://$PWD/protocol/dds/cyclonedds-localhost.xml
     Loopback only; unicast discovery to 127.0.0.1 (lo has no multicast). -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain Id="any">
    <General>
      <Interfaces><NetworkInterface name="lo"/></Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>
      <Peers><Peer address="127.0.0.1"/></Peers>
    </Discovery>
  </Domain>
</CycloneDDS>
