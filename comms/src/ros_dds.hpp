#pragma once
// What every ROS 2-shaped endpoint of comms shares (odometry_link.cpp, cloud_link.cpp):
// a participant made the way rmw_cyclonedds_cpp makes one, QoS handles, and the history
// and reliability a ROS 2 endpoint sets. Internal to comms/src.
#include <time.h>

#include <cstdint>
#include <memory>
#include <string>

#include <dds/dds.h>

#include "convoy/comms/dds_link.hpp"  // CommsError
#include "convoy/comms/odometry_link.hpp"  // kMaxRosDomain
#include "dds_util.hpp"

namespace convoy::comms::ros_dds {

using dds::mono_ns;
using dds::Qos;

// Inline XML can be long: error messages quote its start.
inline std::string quoted_config(const std::string& uri) {
  return "'" + (uri.size() > 100 ? uri.substr(0, 100) + "..." : uri) + "'";
}

// One participant on one domain, and the domain if we created it.
struct Participant {
  dds_entity_t domain = 0;  // > 0 only if this participant created it
  dds_entity_t participant = 0;

  void open(const char* who, std::uint32_t domain_id, const std::string& config_uri, const dds_qos_t* qos) {
    const std::string pre = std::string(who) + ": ";
    if (domain_id > kMaxRosDomain) {
      throw CommsError(pre + "domain " + std::to_string(domain_id) + " is outside the ROS_DOMAIN_ID range 0.." +
                       std::to_string(kMaxRosDomain));
    }
    if (!config_uri.empty()) {
      const dds_entity_t d = dds_create_domain(domain_id, config_uri.c_str());
      // PRECONDITION_NOT_MET: this process has the domain already (convoyd's DdsLink on
      // the same id); a second one with the same id cannot exist, so we join that one.
      if (d < 0 && d != DDS_RETCODE_PRECONDITION_NOT_MET) {
        throw CommsError(pre + "Cyclone DDS refused the configuration " + quoted_config(config_uri) +
                         " for domain " + std::to_string(domain_id) + ": " + dds_strretcode(d) +
                         " (Cyclone's log on stderr names the element or the file)");
      }
      if (d > 0) domain = d;
    }
    participant = dds_create_participant(domain_id, qos, nullptr);
    if (participant < 0) {
      const dds_return_t rc = participant;
      participant = 0;
      close();
      throw CommsError(pre + "cannot create a DDS participant on domain " + std::to_string(domain_id) + ": " +
                       dds_strretcode(rc));
    }
  }
  // Deleting the participant deletes its readers and writers, and waits for listener
  // calls in progress to finish.
  void close() {
    if (participant > 0) dds_delete(participant);
    if (domain > 0) dds_delete(domain);
    participant = domain = 0;
  }
};

inline dds_entity_t created(dds_entity_t e, const char* who, const char* what, const std::string& topic) {
  if (e < 0) throw CommsError(std::string(who) + ": cannot create " + what + " for '" + topic + "': " + dds_strretcode(e));
  return e;
}

// The history and reliability both sides set; the rest of what a ROS 2 default
// endpoint has (volatile, automatic liveliness with no lease, no deadline) is DDS's default.
inline void set_history_and_reliability(dds_qos_t* q, bool reliable, std::int32_t depth) {
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, depth);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  if (reliable) {
    // rmw_cyclonedds_cpp: max blocking time infinite (create_readwrite_qos).
    dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_INFINITY);
  } else {
    dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  }
}

}  // namespace convoy::comms::ros_dds
