// DDS Security for the link's participant: the identity directory convoy-keys makes,
// checked (security_dir_problem, dds_link.hpp), and the QoS properties that load
// Cyclone's built-in plugins with it.
#include "dds_security.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <string>
#include <utility>

#include "convoy/comms/dds_link.hpp"

namespace convoy::comms {

namespace {

// An identity directory's files, as toolchain/convoy-keys makes them.
const char* const kSecurityFiles[] = {"identity_ca.pem", "cert.pem", "key.pem", "permissions_ca.pem", "governance.p7s",
                                      "permissions.p7s"};

}  // namespace

// By participant QoS properties (the DDS Security specification's names, as Cyclone reads
// them): the three built-in plugins from Debian's libddsc package, and the identity's files.
void apply_security(dds_qos_t* q, const std::string& dir) {
  const std::string lib = CONVOY_DDS_SECURITY_LIB_DIR;
  const auto file = [&](const char* name) { return "file:" + dir + "/" + name; };
  const std::pair<std::string, std::string> props[] = {
      {"dds.sec.auth.library.path", lib + "/libdds_security_auth.so"},
      {"dds.sec.auth.library.init", "init_authentication"},
      {"dds.sec.auth.library.finalize", "finalize_authentication"},
      {"dds.sec.crypto.library.path", lib + "/libdds_security_crypto.so"},
      {"dds.sec.crypto.library.init", "init_crypto"},
      {"dds.sec.crypto.library.finalize", "finalize_crypto"},
      {"dds.sec.access.library.path", lib + "/libdds_security_ac.so"},
      {"dds.sec.access.library.init", "init_access_control"},
      {"dds.sec.access.library.finalize", "finalize_access_control"},
      {"dds.sec.auth.identity_ca", file("identity_ca.pem")},
      {"dds.sec.auth.identity_certificate", file("cert.pem")},
      {"dds.sec.auth.private_key", file("key.pem")},
      {"dds.sec.access.permissions_ca", file("permissions_ca.pem")},
      {"dds.sec.access.governance", file("governance.p7s")},
      {"dds.sec.access.permissions", file("permissions.p7s")},
  };
  for (const auto& [k, v] : props) dds_qset_prop(q, k.c_str(), v.c_str());
}

std::string security_dir_problem(const std::string& dir) {
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    return dir + ": no DDS Security directory (make one per truck with toolchain/convoy-keys, or run with --no-security)";
  }
  for (const char* f : kSecurityFiles) {
    const std::string path = dir + "/" + f;
    if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode) || ::access(path.c_str(), R_OK) != 0) {
      return path + ": missing or unreadable (toolchain/convoy-keys makes it)";
    }
    if (std::string(f) == "key.pem" && (st.st_mode & 0077) != 0) {
      return path + ": the private key is readable by others (chmod 600 it)";
    }
    if ((st.st_mode & 0022) != 0) return path + ": writable by others (the trust anchors and grants must not be)";
  }
  if (::stat(dir.c_str(), &st) == 0 && (st.st_mode & 0022) != 0) {
    return dir + ": writable by others (chmod go-w it: its files are this truck's identity and trust anchors)";
  }
  return {};
}


}  // namespace convoy::comms
