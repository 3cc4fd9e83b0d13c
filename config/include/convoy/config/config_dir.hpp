#pragma once
// Where the programs find their default files (truck.yaml, controller.yaml, scenarios/,
// dds/): the source tree's config/ in a developer's build, where it is there, else the
// installed one (/etc/convoy from the .deb). Explicit paths on the command line always win.
#include <filesystem>
#include <string>
#include <system_error>

namespace convoy::config {

[[nodiscard]] inline const std::string& default_config_dir() {
  static const std::string dir = [] {
    std::error_code ec;
    return std::filesystem::is_directory(CONVOY_CONFIG_DIR, ec) ? std::string(CONVOY_CONFIG_DIR)
                                                                : std::string(CONVOY_INSTALLED_CONFIG_DIR);
  }();
  return dir;
}

}  // namespace convoy::config
