<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on the trucks' Wi-Fi mesh (and in convoy-launch - -netns, where each
     truck has one veth into a bridge).
     * Interface: picked automatically (the one non-loopback interface of a truck); set
       <NetworkInterface name="wlan0"/> instead when a truck has more than one.
     * Multicast for discovery only (spdp): state samples go unicast to the two
       neighbours that match, so a mesh node does not rebroadcast every truck's state.
     * 1400-byte messages: no IP fragmentation over Wi-Fi, where one lost fragment
       loses the sample.
     * The receive thread (one: MultipleReceiveThreads false) runs SCHED_FIFO 55 (below convoyd's guard, hal_io and control): a loaded
       Jetson must not delay neighbour states. Needs CAP_SYS_NICE (the systemd unit
       grants it); without it Cyclone refuses to start and convoyd says so.
     The domain id comes from the process (convoyd - -domain), hence id="any". -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface autodetermine="true"/>
      </Interfaces>
      <AllowMulticast>spdp</AllowMulticast>
      <MaxMessageSize>1400B</MaxMessageSize>
    </General>
    <Threads>
      <Thread name="recv">
        <Scheduling><Class>realtime</Class><Priority>55</Priority></Scheduling>
      </Thread>
    </Threads>
    <Internal>
      <!-- One receive thread for all sockets: the one the scheduling settings reach. -->
      <MultipleReceiveThreads>false</MultipleReceiveThreads>
    </Internal>
  </Domain>
</CycloneDDS>
