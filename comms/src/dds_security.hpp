#pragma once
// DDS Security on a participant's QoS (dds_security.cpp). Internal to comms/src.
#include <string>

#include <dds/dds.h>

namespace convoy::comms {

// The DDS Security properties for the identity in `dir` (checked first with
// security_dir_problem): Cyclone's built-in plugins by full path and the identity's files.
void apply_security(dds_qos_t* q, const std::string& dir);

}  // namespace convoy::comms
