<?xml version="1.0" encoding="UTF-8"?>
<!-- Cyclone DDS on the trucks' Wi-Fi mesh (and in convoy-launch - -netns, where each
     truck has one veth into a bridge).
     * Interface: picked automatically (the one non-loopback interface of a truck); set
       <NetworkInterface name="wlan0"/> instead when a truck has more than one.
     * Multicast for discovery only (spdp): state samples go unicast to the two
       neighbours that match, so a mesh node does not rebroadcast every truck's state.
     * 1400-byte messages: no IP fragmentation over Wi-Fi, where one lost fragment
       loses the sample.
     * One receive thread (MultipleReceiveThreads false). convoyd runs it at SCHED_FIFO
       runtime.dds_receive_priority (config/truck.yaml, 55: below guard, hal_io and
       control) when it may (the systemd unit grants CAP_SYS_NICE), so that a loaded
       Jetson does not delay neighbour states; it adds that to this file itself, because
       Cyclone refuses to start at all when a priority written here is not granted.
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
    <Internal>
      <!-- One receive thread for all sockets: the one the scheduling settings reach. -->
      <MultipleReceiveThreads>false</MultipleReceiveThreads>
    </Internal>
  </Domain>
</CycloneDDS>
