# config: the YAML files the trucks run with, the one strict YAML reader every file goes
# through (yaml_reader.cpp: parameter files here, scenario files in app/sim) and the
# parameter schema on top of it (controller_config.cpp). Code here runs at start-up only.
add_library(convoy_config src/yaml_reader.cpp src/controller_config.cpp src/truck_config.cpp)
add_library(convoy::config ALIAS convoy_config)
target_include_directories(convoy_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# yaml-cpp is public: the reader's header hands out YAML::Node. config links nothing of
# app/, so convoy_sim may link it without a cycle.
target_link_libraries(convoy_config PUBLIC convoy::control yaml-cpp PRIVATE convoy_warnings)
# The programs' default files: this source tree's, or once installed /etc/convoy
# (include/convoy/config/config_dir.hpp).
include(GNUInstallDirs)
target_compile_definitions(convoy_config PUBLIC
  CONVOY_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}" CONVOY_INSTALLED_CONFIG_DIR="${CMAKE_INSTALL_FULL_SYSCONFDIR}/convoy")
