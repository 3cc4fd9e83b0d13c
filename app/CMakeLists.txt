# app: executables and, later, the runtime (task table, lock-free channels, profiler,
# mode state machine, the per-truck stack).
# The field log: its records defined once (schema, CDR encoder and decoder), a small MCAP
# writer and reader. Plain C++: convoyd writes it, convoy-log and the tests read it.
add_library(convoy_fieldlog fieldlog/src/mcap_writer.cpp fieldlog/src/mcap_reader.cpp fieldlog/src/field_log.cpp
            fieldlog/src/log_file.cpp)
add_library(convoy::fieldlog ALIAS convoy_fieldlog)
target_include_directories(convoy_fieldlog PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/fieldlog/include)
target_link_libraries(convoy_fieldlog PRIVATE convoy_warnings)

# The per-truck stack: one step function shared by the simulator and convoyd.
# The truck: stack::Truck (truck.hpp) holds every decision a truck makes, over the
# controller stacks (ours or the paper's base controller).
add_library(convoy_stack stack/src/truck.cpp stack/src/mode_machine.cpp stack/src/truck_stack.cpp
            stack/src/base_stack.cpp stack/src/any_stack.cpp stack/src/truck_record.cpp)
add_library(convoy::stack ALIAS convoy_stack)
target_include_directories(convoy_stack PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/stack/include)
target_link_libraries(convoy_stack PUBLIC convoy::control convoy::hal convoy::config convoy::perception convoy::fieldlog
                      PRIVATE convoy_warnings)

add_executable(convoy-demo convoy_demo.cpp)
target_link_libraries(convoy-demo PRIVATE convoy::control convoy::config CLI11::CLI11 convoy_warnings)

# SVG plots (time-series panels, maps in metres) for convoy-sim and convoy-log. Plain C++
# on purpose: no convoy library, so a tool that reads field logs draws without the simulator.
add_library(convoy_plot STATIC plot/src/svg_plot.cpp plot/src/draw.cpp plot/src/numbers.cpp)
add_library(convoy::plot ALIAS convoy_plot)
target_include_directories(convoy_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/plot/include)
target_link_libraries(convoy_plot PRIVATE convoy_warnings)

# The lock-step simulator: scenarios, the run loop and its reports.
add_library(convoy_sim sim/src/scenario.cpp sim/src/simulator.cpp sim/src/string_gains.cpp sim/src/report.cpp
            sim/src/faults.cpp)
add_library(convoy::sim ALIAS convoy_sim)
target_include_directories(convoy_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sim/include)
# Scenario files are read by config's YAML reader (private: sim's headers do not show it).
target_link_libraries(convoy_sim PUBLIC convoy::stack convoy::world nlohmann_json::nlohmann_json
                      PRIVATE convoy::lidar_sim convoy::perception convoy::config convoy::plot yaml-cpp convoy_warnings)

add_executable(convoy-sim convoy_sim.cpp)
target_link_libraries(convoy-sim PRIVATE convoy::sim convoy::config convoy::runtime CLI11::CLI11 convoy_warnings)

# The runtime: static task table, real-time set-up, lock-free channels, timing
# histograms, mode machine and stall guard. Boost.Lockfree is header-only.
find_package(Boost 1.74 REQUIRED)
add_library(convoy_runtime runtime/src/realtime.cpp runtime/src/histogram.cpp runtime/src/stall_guard.cpp
            runtime/src/profile_report.cpp)
add_library(convoy::runtime ALIAS convoy_runtime)
target_include_directories(convoy_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runtime/include)
target_link_libraries(convoy_runtime PUBLIC convoy::hal Boost::headers nlohmann_json::nlohmann_json
                      PRIVATE convoy_warnings)

# Process-wide allocation counting (interposes malloc/new); linked into convoyd and the
# tests that prove the real-time path allocates nothing.
add_library(convoy_alloc_hook STATIC runtime/src/alloc_hook.cpp)
target_include_directories(convoy_alloc_hook PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/runtime/include)
target_link_libraries(convoy_alloc_hook PRIVATE convoy_warnings)

# convoyd: the real-time executable, one per truck.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
# Its rooms are a library, so tests drive single activations of its tasks
# (tests/unit/test_hosts.cpp); main.cpp is the command line alone.
add_library(convoy_convoyd STATIC convoyd/setup.cpp convoyd/run.cpp convoyd/report.cpp convoyd/control_task.cpp
            convoyd/hal_io_task.cpp convoyd/comms_task.cpp convoyd/guard_task.cpp convoyd/telemetry_task.cpp
            convoyd/perception_task.cpp convoyd/logger_task.cpp)
target_include_directories(convoy_convoyd PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The version the field log records: the project's and the source tree's `git describe`,
# read at every build (a configure-time value went stale between configures).
set(CONVOY_VERSION_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/convoy_version.hpp)
add_custom_target(convoy_version
                  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${CONVOY_VERSION_HEADER}
                          -DVERSION=${PROJECT_VERSION} -P ${CMAKE_CURRENT_SOURCE_DIR}/convoyd/version.cmake
                  BYPRODUCTS ${CONVOY_VERSION_HEADER} COMMENT "convoy version from git describe" VERBATIM)
add_dependencies(convoy_convoyd convoy_version)
target_include_directories(convoy_convoyd PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(convoy_convoyd PUBLIC convoy::runtime convoy::comms convoy::stack convoy::sim convoy::config
                      convoy::hal_backends convoy::lidar convoy::perception convoy_alloc_hook PkgConfig::SYSTEMD
                      Threads::Threads PRIVATE convoy_warnings)
add_executable(convoyd convoyd/main.cpp)
target_link_libraries(convoyd PRIVATE convoy_convoyd CLI11::CLI11 convoy_warnings)
install(TARGETS convoyd convoy-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# convoy-launch: a real multi-process convoy (L convoyd, one DDS domain per run, netns).
add_executable(convoy-launch launch/main.cpp launch/options.cpp launch/session.cpp launch/netns.cpp launch/trucks.cpp
               launch/checker.cpp launch/report.cpp)
target_link_libraries(convoy-launch PRIVATE convoy::comms convoy::runtime convoy::sim convoy::config convoy::world CLI11::CLI11
                      convoy_warnings)
add_dependencies(convoy-launch convoyd)
# The keys tool it runs for each run's throw-away DDS Security material (CONVOY_KEYS
# overrides; installed, convoy-keys on the PATH).
target_compile_definitions(convoy-launch PRIVATE CONVOY_KEYS_PATH="${PROJECT_SOURCE_DIR}/toolchain/convoy-keys")
install(TARGETS convoy-launch RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The station's joystick: the mapping from evdev events to a command (pure,
# joystick_map.cpp), its YAML file, and the device through libevdev.
pkg_check_modules(LIBEVDEV REQUIRED IMPORTED_TARGET libevdev)
add_library(convoy_joystick STATIC station/src/joystick_map.cpp station/src/joystick_config.cpp
            station/src/joystick_device.cpp)
add_library(convoy::joystick ALIAS convoy_joystick)
target_include_directories(convoy_joystick PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/station/include)
target_link_libraries(convoy_joystick PUBLIC PkgConfig::LIBEVDEV PRIVATE convoy::config convoy_warnings)

# convoy-station: the base station (leader commands, live states).
add_executable(convoy-station convoy_station.cpp)
target_link_libraries(convoy-station PRIVATE convoy::comms convoy::runtime convoy::stack convoy::joystick convoy::config
                      CLI11::CLI11 Threads::Threads convoy_warnings)
install(TARGETS convoy-station RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# convoy-log: reads the field logs convoyd writes (info, metrics, export, plot, replay).
# convoy::neighbours (plain C++, no DDS) for comms::Reject's names.
add_library(convoy_logtool STATIC logtool/replay.cpp logtool/info.cpp logtool/metrics.cpp logtool/export_csv.cpp
            logtool/plot_log.cpp)
target_include_directories(convoy_logtool PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/logtool)
target_link_libraries(convoy_logtool PUBLIC convoy::fieldlog convoy::stack convoy::sim convoy::config
                      nlohmann_json::nlohmann_json PRIVATE convoy::neighbours convoy::plot convoy_warnings)
add_executable(convoy-log logtool/main.cpp)
target_link_libraries(convoy-log PRIVATE convoy_logtool CLI11::CLI11 convoy_warnings)
install(TARGETS convoy-log RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# convoy-can: decode candump logs of VESC traffic, encode VESC commands for cansend.
add_executable(convoy-can can/main.cpp can/decode_command.cpp can/encode_command.cpp can/frame_format.cpp)
target_link_libraries(convoy-can PRIVATE convoy::vesc_codec convoy::candump CLI11::CLI11 nlohmann_json::nlohmann_json
                      convoy_warnings)
install(TARGETS convoy-can RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
