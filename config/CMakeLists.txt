# config: the YAML files the trucks run with, and the one parameter schema that reads
# and validates them (controller_config.cpp). Code here runs at start-up only.
add_library(convoy_config src/controller_config.cpp src/truck_config.cpp)
add_library(convoy::config ALIAS convoy_config)
target_include_directories(convoy_config PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(convoy_config PUBLIC convoy::control PRIVATE yaml-cpp convoy_warnings)
target_compile_definitions(convoy_config PUBLIC
  CONVOY_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
