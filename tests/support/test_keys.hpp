#pragma once
// Throw-away DDS Security material for a test (toolchain/convoy-keys, CONVOY_KEYS_PATH):
// DIR/truck-1 .. DIR/truck-N, DIR/station and DIR/observer for one convoy id. Permissions
// name the convoy's partitions, so the keys are made per convoy id.
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace convoy::test {

// Makes the keys (replacing an earlier run's in DIR); returns DIR, or "" if the tool failed.
inline std::string make_keys(const std::string& dir, std::uint64_t convoy_id, int trucks) {
  const std::string cmd = std::string(CONVOY_KEYS_PATH) + " --convoy " + std::to_string(convoy_id) + " --trucks " +
                          std::to_string(trucks) + " --days 2 --force --out '" + dir + "' > /dev/null";
  return std::system(cmd.c_str()) == 0 && std::filesystem::exists(dir + "/truck-1/key.pem") ? dir : std::string();
}

// The keys in DIR when they are there for this many trucks (made by this test for this
// convoy id), else new ones: two participants of one test must share one pair of CAs.
inline std::string keys_for(const std::string& dir, std::uint64_t convoy_id, int trucks) {
  if (std::filesystem::exists(dir + "/truck-" + std::to_string(trucks) + "/key.pem")) return dir;
  return make_keys(dir, convoy_id, trucks);
}

}  // namespace convoy::test
