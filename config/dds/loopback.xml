<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS for tests and for several convoyd on one laptop: loopback only, no
     multicast (lo usually has none), discovery by unicast to the local participant
     indices. The domain id comes from the process (convoyd - -domain), hence id="any". -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="lo"/>
      </Interfaces>
      <AllowMulticast>false</AllowMulticast>
    </General>
    <Discovery>
      <ParticipantIndex>auto</ParticipantIndex>
      <MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>
      <Peers>
        <Peer address="127.0.0.1"/>
      </Peers>
    </Discovery>
    <Internal>
      <!-- One receive thread for all sockets: the one the scheduling settings reach. -->
      <MultipleReceiveThreads>false</MultipleReceiveThreads>
    </Internal>
  </Domain>
</CycloneDDS>
