# Tests (GoogleTest through CTest) and benchmarks (Google Benchmark, not run as tests).
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(PkgConfig REQUIRED)
# IPOPT, the reference optimiser of the iLQR's test and benchmark: required on the host;
# the aarch64 cross build goes without (Debian's arm64 IPOPT cannot be installed beside the
# host's) and leaves out the one test and one benchmark that compare with it.
if(CMAKE_CROSSCOMPILING)
  pkg_check_modules(IPOPT IMPORTED_TARGET ipopt)
else()
  pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
endif()

include(GoogleTest)

add_library(convoy_alloc_counter STATIC support/alloc_counter.cpp)
target_include_directories(convoy_alloc_counter PUBLIC support)
target_link_libraries(convoy_alloc_counter PUBLIC convoy_alloc_hook PRIVATE convoy_warnings)

if(IPOPT_FOUND)
  add_library(convoy_ipopt_ocp STATIC support/ipopt_ocp.cpp)
  target_include_directories(convoy_ipopt_ocp PUBLIC support)
  target_link_libraries(convoy_ipopt_ocp PUBLIC convoy::control PkgConfig::IPOPT)
  target_compile_definitions(convoy_ipopt_ocp INTERFACE CONVOY_HAVE_IPOPT=1)
  # IPOPT's headers do not pass our warning set; the file itself is compiled with the basics.
  target_compile_options(convoy_ipopt_ocp PRIVATE -Wall -Wextra)
else()
  add_library(convoy_ipopt_ocp INTERFACE)
endif()

# convoy_test(NAME LABELS label... SOURCES file... LIBS lib...)
function(convoy_test name)
  cmake_parse_arguments(T "" "" "LABELS;SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE GTest::gtest_main ${T_LIBS} convoy_warnings)
  target_include_directories(${name} PRIVATE support)
  gtest_discover_tests(${name} PROPERTIES LABELS "${T_LABELS}" DISCOVERY_TIMEOUT 60)
endfunction()

convoy_test(test_model   LABELS unit SOURCES unit/test_model.cpp   LIBS convoy::control)
convoy_test(test_path    LABELS unit SOURCES unit/test_path.cpp    LIBS convoy::control)
convoy_test(test_cost    LABELS unit SOURCES unit/test_cost.cpp    LIBS convoy::control)
convoy_test(test_references LABELS unit SOURCES unit/test_references.cpp LIBS convoy::control)
target_include_directories(test_references PRIVATE support)
convoy_test(test_far_neighbours LABELS unit SOURCES unit/test_far_neighbours.cpp LIBS convoy::control convoy::config)
target_include_directories(test_far_neighbours PRIVATE support)
convoy_test(test_box_qp  LABELS unit SOURCES unit/test_box_qp.cpp  LIBS convoy::control)
convoy_test(test_ilqr    LABELS unit SOURCES unit/test_ilqr.cpp    LIBS convoy::control convoy_ipopt_ocp)
convoy_test(test_nonfinite LABELS unit SOURCES unit/test_nonfinite.cpp LIBS convoy::control convoy::config)
convoy_test(test_config  LABELS unit SOURCES unit/test_config.cpp  LIBS convoy::config)
convoy_test(test_realtime_alloc LABELS realtime SOURCES unit/test_realtime_alloc.cpp
            LIBS convoy::control convoy::config convoy_alloc_counter)

convoy_test(test_scenario LABELS unit SOURCES unit/test_scenario.cpp LIBS convoy::sim convoy::config)
convoy_test(test_world LABELS unit SOURCES unit/test_world.cpp LIBS convoy::world)
convoy_test(test_mock_backend LABELS unit SOURCES unit/test_mock_backend.cpp LIBS convoy::hal_mock convoy::hal_backends)
# The CAN bus over a socketpair. Registered by hand rather than by convoy_test: the
# vcan test skips on kernels without AF_CAN, and ctest must show it skipped, not passed.
add_executable(test_can_bus unit/test_can_bus.cpp)
target_link_libraries(test_can_bus PRIVATE GTest::gtest_main convoy::can_bus convoy::runtime convoy_alloc_counter
                      Threads::Threads convoy_warnings)
gtest_discover_tests(test_can_bus PROPERTIES LABELS unit SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" DISCOVERY_TIMEOUT 60)
convoy_test(test_sim LABELS sim SOURCES unit/test_sim.cpp LIBS convoy::sim convoy::config)
convoy_test(test_string_stability LABELS sim SOURCES unit/test_string_stability.cpp LIBS convoy::sim convoy::config)
convoy_test(test_sim_planner LABELS sim SOURCES unit/test_sim_planner.cpp LIBS convoy::sim convoy::config)
# The SVG plots (app/plot): ticks, labels, broken lines, escaping, well-formed XML, and
# convoy-sim's map.svg and metrics.svg drawn through them.
convoy_test(test_plot LABELS plot SOURCES unit/test_plot.cpp LIBS convoy::plot convoy::sim convoy::config)

# The command line: a bad scenario file is exit code 2 with file, line and key.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_scenario.yaml "name: x\nduration_s: 10\ntrucks: 0\ntarget_speed: 4\npath: {type: line, length: 50}\n")
add_test(NAME cli.sim_bad_scenario COMMAND convoy-sim run ${CMAKE_CURRENT_BINARY_DIR}/bad_scenario.yaml)
set_tests_properties(cli.sim_bad_scenario PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "bad_scenario.yaml:3: key 'trucks' = 0 is out of range")
add_test(NAME cli.sim_bad_scenario_exit_code COMMAND sh -c "$<TARGET_FILE:convoy-sim> run ${CMAKE_CURRENT_BINARY_DIR}/bad_scenario.yaml; test $? -eq 2")
set_tests_properties(cli.sim_bad_scenario_exit_code PROPERTIES LABELS cli)
# A key given twice is refused (yaml-cpp alone would keep the first value, unchecked).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/duplicate_key_scenario.yaml "name: x\nduration_s: 10\ntrucks: 3\ntarget_speed: 4\ntrucks: 300\npath: {type: line, length: 50}\n")
add_test(NAME cli.sim_duplicate_key COMMAND sh -c "$<TARGET_FILE:convoy-sim> run ${CMAKE_CURRENT_BINARY_DIR}/duplicate_key_scenario.yaml 2>&1; test $? -eq 2 && echo exit-2")
set_tests_properties(cli.sim_duplicate_key PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "duplicate_key_scenario.yaml:5: key 'trucks' given twice \\(first at line 3\\)\nexit-2")
add_test(NAME cli.sim_speed_above_speed_max COMMAND sh -c "$<TARGET_FILE:convoy-sim> run ${PROJECT_SOURCE_DIR}/config/scenarios/straight.yaml --speed 11 2>&1; test $? -eq 2 && echo exit-2")
set_tests_properties(cli.sim_speed_above_speed_max PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "--speed 11 is above vehicle.speed_max 10 of .*controller.yaml\nexit-2")
# NaN passes CLI11's Range; the flags are checked as text.
add_test(NAME cli.sim_speed_nan COMMAND sh -c "$<TARGET_FILE:convoy-sim> run ${PROJECT_SOURCE_DIR}/config/scenarios/straight.yaml --speed nan 2>&1; test $? -eq 2 && echo exit-2")
set_tests_properties(cli.sim_speed_nan PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "--speed: 'nan' is not a finite number in \\[0, 12\\] m/s\n.*exit-2")
# Outputs are checked before the run, not found unwritable after it (was an uncaught
# filesystem_error, rc 134).
add_test(NAME cli.sim_out_unwritable COMMAND sh -c "$<TARGET_FILE:convoy-sim> run ${PROJECT_SOURCE_DIR}/config/scenarios/straight.yaml --out /proc/forbidden 2>&1; test $? -eq 2 && echo exit-2")
set_tests_properties(cli.sim_out_unwritable PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "--out: cannot create the directory '/proc/forbidden': No such file or directory
.*exit-2")
# A path over the path's capacity is refused, naming the limit (it used to lose its start).
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/long_path_scenario.yaml "name: x
duration_s: 10
trucks: 3
target_speed: 4
path: {type: sine, length: 10000, amplitude: 3, wavelength: 40}
")
add_test(NAME cli.sim_path_too_long COMMAND sh -c "$<TARGET_FILE:convoy-sim> run ${CMAKE_CURRENT_BINARY_DIR}/long_path_scenario.yaml 2>&1; test $? -eq 2 && echo exit-2")
set_tests_properties(cli.sim_path_too_long PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "long_path_scenario.yaml:5: key 'path': the path needs 40001 points at 0.25 m \\(about 10000 m\\), more than a path holds \\(4096 points, 1023.75 m\\)[^\n]*
exit-2")
# The station names each bad line and counts it; the truck would refuse those paths too.
add_test(NAME cli.station_bad_lines COMMAND sh -c "printf 'speed 5 junk\\nwaypoints 0,0 0,0\\nwaypoints 0,0 5000,0 5000,100\\n' | $<TARGET_FILE:convoy-station> --no-security --duration 1 --domain 78 --dds-config ${PROJECT_SOURCE_DIR}/config/dds/loopback.xml --json 2>&1")
set_tests_properties(cli.station_bad_lines PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "speed: expected one number in \\[0, 12\\] m/s
convoy-station: waypoints: the path waypoints 1 and 2 \\(counted from 1\\) are 0 m apart[^\n]*
convoy-station: waypoints: the path needs 20401 points[^\n]*
\\{\"bad_lines\":3,")
add_test(NAME cli.sim_run_infinity_json COMMAND convoy-sim run ${PROJECT_SOURCE_DIR}/config/scenarios/infinity.yaml --json --no-timing)
set_tests_properties(cli.sim_run_infinity_json PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "\"scenario\":\"infinity\",\"controller\":\"convoy\",\"trucks\":3,\"seed\":1")

# convoy-sim sweep: each speed with both controllers, base first, each beside a single
# truck on the course (speed_ratio), read with jq (toolchain/setup.sh installs it); a
# speed above vehicle.speed_max is refused.
add_test(NAME cli.sim_sweep_json COMMAND sh -c "$<TARGET_FILE:convoy-sim> sweep ${PROJECT_SOURCE_DIR}/config/scenarios/infinity.yaml --speeds 4,6 --json --no-timing | jq -e 'length == 4 and [.[].target_speed] == [4, 4, 6, 6] and [.[].controller] == [\"base\", \"convoy\", \"base\", \"convoy\"] and all(.[]; .speed_ratio > 0.9 and .speed_ratio < 1.1 and .single_truck_mean_speed > 0 and .collisions == 0)'")
set_tests_properties(cli.sim_sweep_json PROPERTIES LABELS cli)
add_test(NAME cli.sim_sweep_speed_above_max COMMAND sh -c "$<TARGET_FILE:convoy-sim> sweep ${PROJECT_SOURCE_DIR}/config/scenarios/infinity.yaml --speeds 5,11 2>&1; test $? -eq 2 && echo exit-2")
set_tests_properties(cli.sim_sweep_speed_above_max PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "--speeds 11 is above vehicle.speed_max 10.*exit-2")

# The fault campaign, convoy-sim faults, as a process: every row passes, a failing
# criterion is exit code 1, a folder without a checked scenario exit code 2 (label faults).
add_executable(test_faults integration/test_faults.cpp)
target_link_libraries(test_faults PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json convoy_warnings)
target_compile_definitions(test_faults PRIVATE CONVOY_SIM_PATH="$<TARGET_FILE:convoy-sim>"
                           CONVOY_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(test_faults convoy-sim)
target_include_directories(test_faults PRIVATE support)
gtest_discover_tests(test_faults PROPERTIES LABELS faults DISCOVERY_TIMEOUT 60)

convoy_test(test_truck_config LABELS unit SOURCES unit/test_truck_config.cpp LIBS convoy::config)
convoy_test(test_channels LABELS unit SOURCES unit/test_channels.cpp LIBS convoy::runtime Threads::Threads)
convoy_test(test_thread_sched LABELS unit SOURCES unit/test_thread_sched.cpp LIBS convoy::runtime Threads::Threads)
convoy_test(test_histogram LABELS unit SOURCES unit/test_histogram.cpp LIBS convoy::runtime)
convoy_test(test_mode_machine LABELS unit SOURCES unit/test_mode_machine.cpp LIBS convoy::stack)
convoy_test(test_truck_degrade LABELS unit SOURCES unit/test_truck_degrade.cpp LIBS convoy::stack)
convoy_test(test_stale_neighbours LABELS unit SOURCES unit/test_stale_neighbours.cpp LIBS convoy::stack)
convoy_test(test_stall_guard LABELS unit SOURCES unit/test_stall_guard.cpp LIBS convoy::runtime convoy::stack)
# The field log: records, CDR, the MCAP writer and reader.
convoy_test(test_fieldlog LABELS fieldlog SOURCES unit/test_fieldlog.cpp LIBS convoy::fieldlog)
# The field log read by the reference MCAP reader, @mcap/core under Node.js
# (tests/mcap_reader, installed by toolchain/setup.sh): a convoyd run's file and copies of
# it cut at random offsets read as our reader reads them. Skipped, and shown skipped, when
# tests/mcap_reader/node_modules is absent.
find_program(NODE_EXECUTABLE NAMES node nodejs)
if(NOT NODE_EXECUTABLE)
  set(NODE_EXECUTABLE node)  # the test then fails naming it: toolchain/setup.sh installs Node.js
endif()
add_executable(test_mcap_reference integration/test_mcap_reference.cpp)
target_link_libraries(test_mcap_reference PRIVATE GTest::gtest_main convoy::fieldlog nlohmann_json::nlohmann_json convoy_warnings)
target_include_directories(test_mcap_reference PRIVATE support)
target_compile_definitions(test_mcap_reference PRIVATE CONVOYD_PATH="$<TARGET_FILE:convoyd>" NODE_PATH="${NODE_EXECUTABLE}"
                           MCAP_READER_DIR="${CMAKE_CURRENT_SOURCE_DIR}/mcap_reader" CONVOY_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_mcap_reference convoyd)
gtest_discover_tests(test_mcap_reference PROPERTIES LABELS fieldlog SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" DISCOVERY_TIMEOUT 60)
# convoy-log info, metrics and export as processes, on logs written with the field log's
# writer and on a real convoyd run (label fieldlog).
add_executable(test_convoy_log integration/test_convoy_log.cpp)
target_link_libraries(test_convoy_log PRIVATE GTest::gtest_main convoy::fieldlog convoy::config
                      nlohmann_json::nlohmann_json convoy_warnings)
target_compile_definitions(test_convoy_log PRIVATE CONVOY_LOG_PATH="$<TARGET_FILE:convoy-log>"
                           CONVOYD_PATH="$<TARGET_FILE:convoyd>" CONVOY_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_convoy_log convoy-log convoyd)
target_include_directories(test_convoy_log PRIVATE support)
gtest_discover_tests(test_convoy_log PROPERTIES LABELS fieldlog DISCOVERY_TIMEOUT 60)
# One truck, three hosts: the simulator's and convoyd's control task give identical commands.
convoy_test(test_hosts LABELS hosts SOURCES unit/test_hosts.cpp LIBS convoy_convoyd convoy::sim)
convoy_test(test_neighbour_table LABELS unit SOURCES unit/test_neighbour_table.cpp LIBS convoy::neighbours convoy_convoyd)
convoy_test(test_station_check LABELS unit SOURCES unit/test_station_check.cpp LIBS convoy::neighbours)
convoy_test(test_clock_sync LABELS unit SOURCES unit/test_clock_sync.cpp LIBS convoy::neighbours)

# The VESC CAN codec and the candump reader (suites Vesc*).
convoy_test(test_vesc_link LABELS unit SOURCES unit/test_vesc_link.cpp LIBS convoy::vesc_drivers)
convoy_test(test_estimator_odometry LABELS unit SOURCES unit/test_estimator_odometry.cpp LIBS convoy::hal_vesc)
convoy_test(test_vesc_codec LABELS unit SOURCES unit/test_vesc_codec.cpp
            LIBS convoy::vesc_codec convoy::candump convoy_alloc_counter)
# convoy-can as a process: recorded candump file, encode -> decode, exit codes (VescCli.*).
add_executable(test_convoy_can integration/test_convoy_can.cpp)
target_link_libraries(test_convoy_can PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json convoy_warnings)
target_compile_definitions(test_convoy_can PRIVATE CONVOY_CAN_PATH="$<TARGET_FILE:convoy-can>"
                           CONVOY_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
add_dependencies(test_convoy_can convoy-can)
target_include_directories(test_convoy_can PRIVATE support)
gtest_discover_tests(test_convoy_can PROPERTIES LABELS cli DISCOVERY_TIMEOUT 60)
# The README's pipeline, literally: what encode prints is what cansend (and candump) carry.
add_test(NAME convoy_can.encode_pipes_into_decode
         COMMAND sh -c "$<TARGET_FILE:convoy-can> encode SET_RPM 5 12000 | sed 's/^cansend /(0.000000) /' | $<TARGET_FILE:convoy-can> decode --json")
set_tests_properties(convoy_can.encode_pipes_into_decode PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "\"id\":\"00000305\",\"status\":\"ok\",\"vesc_id\":5,\"packet\":\"SET_RPM\",\"erpm\":12000")

# convoyd as a process. The soak and the allocation proof carry the label realtime.
add_executable(test_convoyd integration/test_convoyd.cpp)
target_link_libraries(test_convoyd PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json convoy::comms convoy::fieldlog
                      convoy_warnings)
# A neighbour that exists only on the wire, for the LiDAR check across processes.
add_executable(phantom_truck support/phantom_truck.cpp)
target_link_libraries(phantom_truck PRIVATE convoy::comms CLI11::CLI11 convoy_warnings)
target_compile_definitions(test_convoyd PRIVATE CONVOYD_PATH="$<TARGET_FILE:convoyd>" CONVOY_CAN_PATH="$<TARGET_FILE:convoy-can>"
                           CONVOY_LOG_PATH="$<TARGET_FILE:convoy-log>"
                           PHANTOM_TRUCK_PATH="$<TARGET_FILE:phantom_truck>" CONVOY_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_convoyd convoyd convoy-can convoy-log phantom_truck)
target_include_directories(test_convoyd PRIVATE support)
target_compile_definitions(test_convoyd PRIVATE CONVOY_KEYS_PATH="${PROJECT_SOURCE_DIR}/toolchain/convoy-keys")
# Registered from the source at configure time, not discovered: the process tests carry
# two labels (cli, fault), and gtest_discover_tests splits a list-valued LABELS into
# separate properties whatever the escaping.
gtest_add_tests(TARGET test_convoyd SOURCES integration/test_convoyd.cpp TEST_LIST convoyd_tests)
set(convoyd_rt_tests ${convoyd_tests})
list(FILTER convoyd_rt_tests INCLUDE REGEX "^ConvoydRealtime\\.")
list(FILTER convoyd_tests EXCLUDE REGEX "^ConvoydRealtime\\.")
set(convoyd_perception_tests ${convoyd_tests})
list(FILTER convoyd_perception_tests INCLUDE REGEX "^ConvoydPerception\\.")
list(FILTER convoyd_tests EXCLUDE REGEX "^ConvoydPerception\\.")
set(convoyd_log_tests ${convoyd_tests})
list(FILTER convoyd_log_tests INCLUDE REGEX "^ConvoydLog\\.")
list(FILTER convoyd_tests EXCLUDE REGEX "^ConvoydLog\\.")
set_tests_properties(${convoyd_log_tests} PROPERTIES LABELS "fieldlog;cli")
set_tests_properties(${convoyd_tests} PROPERTIES LABELS "cli;fault" SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
set_tests_properties(${convoyd_rt_tests} PROPERTIES LABELS "realtime" SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
set_tests_properties(${convoyd_perception_tests} PROPERTIES LABELS "perception;cli")
# The 60 s soak asserts that the guard never trips on missed deadlines: beside two
# multi-process convoys on 2 CPUs it did (3 full runs in a row), alone never. It runs
# alone: ctest starts it when nothing else runs.
set_tests_properties(ConvoydRealtime.SixtySecondsWithoutAllocationOrMajorPageFault PROPERTIES RUN_SERIAL TRUE)

# convoy-launch's checker (app/launch/checker.cpp, built here from its source): its model
# of a truck it cannot hear, against the mock backend that truck runs.
convoy_test(test_launch_checker LABELS unit SOURCES unit/test_launch_checker.cpp ${PROJECT_SOURCE_DIR}/app/launch/checker.cpp
            LIBS convoy::hal_mock convoy::comms convoy::runtime convoy::sim convoy::config convoy::world)
target_include_directories(test_launch_checker PRIVATE ${PROJECT_SOURCE_DIR}/app/launch)
target_compile_definitions(test_launch_checker PRIVATE CONVOY_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

# The wall-clock shift for tests (support/clock_shift.c): LD_PRELOAD it into one process
# with CONVOY_CLOCK_SHIFT=OFFSET_S or OFFSET_S@T_S and that process's CLOCK_REALTIME
# (clock_gettime, gettimeofday, time, timespec_get) runs OFFSET_S ahead, CLOCK_MONOTONIC
# untouched, and CLOCK_REALTIME deadlines of pthread_cond_timedwait are on the shifted
# clock. test_clock_shift runs clock_probe with it (label unit). The library and the
# probe are built without sanitizers: a sanitizer's runtime must come first in a process,
# which a preloaded instrumented library would not let it, and the probe is only read.
add_library(clock_shift MODULE support/clock_shift.c)
add_executable(clock_probe support/clock_probe.cpp)
target_link_libraries(clock_probe PRIVATE Threads::Threads convoy_warnings)
if(CONVOY_SANITIZE)
  foreach(plain clock_shift clock_probe)
    target_compile_options(${plain} PRIVATE -fno-sanitize=all)
    target_link_options(${plain} PRIVATE -fno-sanitize=all)
  endforeach()
  # link_libraries() of the top CMakeLists.txt gives every target TSan's suppressions,
  # an instrumented object: not these two.
  set_property(TARGET clock_shift PROPERTY LINK_LIBRARIES "")
  set_property(TARGET clock_probe PROPERTY LINK_LIBRARIES Threads::Threads convoy_warnings)
endif()
target_link_libraries(clock_shift PRIVATE ${CMAKE_DL_LIBS} Threads::Threads)
target_compile_options(clock_shift PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion $<$<BOOL:${CONVOY_WERROR}>:-Werror>)
convoy_test(test_clock_shift LABELS unit SOURCES unit/test_clock_shift.cpp)
target_include_directories(test_clock_shift PRIVATE support)
target_compile_definitions(test_clock_shift PRIVATE CLOCK_SHIFT_LIBRARY="$<TARGET_FILE:clock_shift>"
                           CLOCK_PROBE_PATH="$<TARGET_FILE:clock_probe>")
add_dependencies(test_clock_shift clock_shift clock_probe)

# convoy-launch's command line (app/launch/options.cpp, built here from its source):
# --truck-env and the faults, the values refused and their messages.
convoy_test(test_launch_options LABELS "unit" SOURCES unit/test_launch_options.cpp ${PROJECT_SOURCE_DIR}/app/launch/options.cpp
            LIBS CLI11::CLI11 convoy::runtime)
target_include_directories(test_launch_options PRIVATE ${PROJECT_SOURCE_DIR}/app/launch)
target_compile_definitions(test_launch_options PRIVATE CONVOY_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

# The multi-process convoy (Cyclone DDS between real processes). Label launch.
add_executable(test_launch integration/test_launch.cpp)
target_link_libraries(test_launch PRIVATE GTest::gtest_main nlohmann_json::nlohmann_json convoy::fieldlog convoy_warnings)
target_compile_definitions(test_launch PRIVATE CONVOY_LAUNCH_PATH="$<TARGET_FILE:convoy-launch>"
                           CONVOY_STATION_PATH="$<TARGET_FILE:convoy-station>" CONVOYD_PATH="$<TARGET_FILE:convoyd>"
                           CONVOY_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config" CLOCK_SHIFT_LIBRARY="$<TARGET_FILE:clock_shift>"
                           PHANTOM_TRUCK_PATH="$<TARGET_FILE:phantom_truck>"
                           CONVOY_KEYS_PATH="${PROJECT_SOURCE_DIR}/toolchain/convoy-keys")
target_include_directories(test_launch PRIVATE support)
add_dependencies(test_launch convoy-launch convoy-station convoyd clock_shift phantom_truck)
# Under a sanitizer a truck's control period costs several times more (ASan at -O0: an
# iLQR step of N = 40 took 10.9 ms of the 20 ms period, so three trucks wanted 1.6 of
# this machine's 2 CPUs and the stall guard rightly latched SAFE_STOP). The launch tests
# then run the trucks on a truck file of their own, made here from the shipped ones:
# control steps at 40 ms over a 20-step horizon (the same 0.8 s ahead), a quarter of
# the load. Everything else is the shipped configuration.
if(CONVOY_SANITIZE)
  set(shipped_config ${PROJECT_SOURCE_DIR}/config)
  set(sanitized_config ${CMAKE_CURRENT_BINARY_DIR}/sanitized_config)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${shipped_config}/controller.yaml ${shipped_config}/truck.yaml)
  file(READ ${shipped_config}/controller.yaml controller_text)
  string(REGEX REPLACE "period_s: 0\\.02( +#)" "period_s: 0.04\\1" controller_text "${controller_text}")
  string(REGEX REPLACE "horizon: 40( +#)" "horizon: 20\\1" controller_text "${controller_text}")
  if(NOT controller_text MATCHES "period_s: 0\\.04 " OR NOT controller_text MATCHES "horizon: 20 ")
    message(FATAL_ERROR "tests: config/controller.yaml no longer holds 'period_s: 0.02' and 'horizon: 40'; update the sanitized launch config")
  endif()
  file(WRITE ${sanitized_config}/controller.yaml "# Made by tests/CMakeLists.txt from config/controller.yaml for sanitizer builds.\n${controller_text}")
  configure_file(${shipped_config}/truck.yaml ${sanitized_config}/truck.yaml COPYONLY)  # controller_file: controller.yaml, beside it
  target_compile_definitions(test_launch PRIVATE CONVOY_LAUNCH_TRUCK_CONFIG="${sanitized_config}/truck.yaml")
endif()
gtest_discover_tests(test_launch PROPERTIES LABELS "launch" DISCOVERY_TIMEOUT 60)

# ROS 2 odometry: the link in-process (unit), and fed by ros_odom_pub, a stand-in for a
# ROS 2 estimator, as another process (launch).
add_executable(ros_odom_pub support/ros_odom_pub.cpp)
target_link_libraries(ros_odom_pub PRIVATE convoy::comms CLI11::CLI11 convoy_warnings)
convoy_test(test_odometry_link LABELS unit SOURCES unit/test_odometry_link.cpp LIBS convoy::comms)
convoy_test(test_cloud_link LABELS perception SOURCES unit/test_cloud_link.cpp LIBS convoy::comms)
target_compile_definitions(test_odometry_link PRIVATE CONVOY_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
target_compile_definitions(test_cloud_link PRIVATE CONVOY_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_executable(test_ros_odometry integration/test_ros_odometry.cpp)
target_link_libraries(test_ros_odometry PRIVATE GTest::gtest_main convoy::comms nlohmann_json::nlohmann_json convoy_warnings)
target_include_directories(test_ros_odometry PRIVATE support)
target_compile_definitions(test_ros_odometry PRIVATE ROS_ODOM_PUB_PATH="$<TARGET_FILE:ros_odom_pub>"
                           CONVOY_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
add_dependencies(test_ros_odometry ros_odom_pub)
gtest_discover_tests(test_ros_odometry PROPERTIES LABELS "launch" DISCOVERY_TIMEOUT 60)

# Every unit (the build tree's copies, systemd/CMakeLists.txt: convoyd@ with its drop-in,
# convoyd-mock@, convoy-can@, as templates and as instances) must pass systemd-analyze
# verify without a single line of output: verify exits 0 on warnings.
find_program(SYSTEMD_ANALYZE systemd-analyze REQUIRED)
set(convoy_unit_dir ${PROJECT_BINARY_DIR}/systemd/build-tree)
set(convoy_units convoyd@.service convoyd@1.service convoyd-mock@.service convoyd-mock@1.service
    convoy-can@.service convoy-can@can0.service)
list(TRANSFORM convoy_units PREPEND ${convoy_unit_dir}/)
list(JOIN convoy_units " " convoy_units)
add_test(NAME systemd.verify_unit
         COMMAND sh -c "out=$(${SYSTEMD_ANALYZE} verify ${convoy_units} 2>&1); rc=$?; printf '%s' \"$out\"; test $rc -eq 0 && test -z \"$out\"")
set_tests_properties(systemd.verify_unit PROPERTIES LABELS cli)
# The sandbox: systemd-analyze security's exposure of both convoyd units at most 2.0
# (--threshold is in tenths and exits nonzero above it); --offline reads the unit files,
# drop-in included, without a running systemd.
add_test(NAME systemd.security_exposure
         COMMAND sh -c "rc=0; for u in convoyd@1.service convoyd-mock@1.service; do out=$(${SYSTEMD_ANALYZE} security --offline=yes --threshold=20 ${convoy_unit_dir}/$u 2>&1) || rc=1; printf '%s\\n' \"$out\" | tail -n 1; done; exit $rc")
set_tests_properties(systemd.security_exposure PROPERTIES LABELS cli)

# The .deb (CPack from this build tree) unpacked into a scratch root and checked: files,
# Depends, conffiles, the binaries run, every unit verified there (label deploy).
add_test(NAME deploy.deb COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_deb.sh ${PROJECT_BINARY_DIR})
set_tests_properties(deploy.deb PROPERTIES LABELS deploy TIMEOUT 300)
add_test(NAME deploy.truck_config COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_truck_config.sh ${PROJECT_SOURCE_DIR}
         $<TARGET_FILE:convoyd>)
set_tests_properties(deploy.truck_config PROPERTIES LABELS deploy)

# The MicroStrain MIP IMU: parser, decoder and encoder; the serial driver and the
# simulated IMU on a pty, end to end, with the allocation proof of SerialImu::read.
convoy_test(test_mip LABELS unit SOURCES unit/test_mip.cpp LIBS convoy::mip)
target_compile_definitions(test_mip PRIVATE CONVOY_MIP_CORPUS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/mip")
convoy_test(test_serial_imu LABELS unit SOURCES unit/test_serial_imu.cpp
            LIBS convoy::serial_imu convoy::pty_imu convoy_alloc_counter)

add_subdirectory(bench)
if(NOT CMAKE_CROSSCOMPILING)  # libFuzzer is the host's clang; the fuzz target runs on the host
  add_subdirectory(fuzz)
endif()


# --- hal/lidar: VLP-16 driver
# The packet codec against hand-built bytes, the assembler, the driver over UDP on
# loopback and the allocation proof of the steady state.
convoy_test(test_vlp16 LABELS perception SOURCES unit/test_vlp16.cpp LIBS convoy::lidar convoy_alloc_counter)

# --- hal/sim: simulated LiDAR
convoy_test(test_lidar_sim LABELS perception SOURCES unit/test_lidar_sim.cpp
            LIBS convoy::lidar_sim convoy_alloc_counter)

# --- perception: mask, grid, neighbour check
convoy_test(test_perception LABELS perception SOURCES unit/test_perception.cpp
            LIBS convoy::perception convoy::perception_testing convoy_alloc_counter)

# --- hal/mock: simulated VLP-16 packets
# The mock backend's simulated LiDAR on loopback into the real driver: its scans point by
# point against the ray caster's, the other trucks from the host's seqlock, send errors
# counted, the world thread at 10 Hz, and no allocation in a world step with the LiDAR.
convoy_test(test_mock_lidar LABELS perception SOURCES unit/test_mock_lidar.cpp
            LIBS convoy::hal_mock convoy::lidar convoy::lidar_sim convoy_alloc_counter)

# --- control: local planner
# The occupancy view, the blocked check, the path set and its lookup against a
# brute-force check, the speed scaling, the hysteresis and the allocation proof of select().
convoy_test(test_local_planner LABELS unit SOURCES unit/test_local_planner.cpp LIBS convoy::control convoy_alloc_counter)
# The path-following iLQR in closed loop with the bicycle model.
convoy_test(test_path_follower LABELS unit SOURCES unit/test_path_follower.cpp LIBS convoy::control)
# Algorithm 1 in the truck stack: the check, the planner, the brake, the lead's cleared
# footprint, and the allocation proof of a step with the planner on.
convoy_test(test_stack_planner LABELS unit SOURCES unit/test_stack_planner.cpp LIBS convoy::stack convoy_alloc_counter)

# The station's joystick (app/station): the mapping on recorded evdev events, its file,
# the reader loop on raw input_event records in a pipe, the device's errors, and a
# uinput pad where /dev/uinput exists (skipped and shown skipped otherwise).
add_executable(test_joystick unit/test_joystick.cpp)
target_link_libraries(test_joystick PRIVATE GTest::gtest_main convoy::joystick convoy::config convoy_alloc_counter
                      convoy_warnings)
gtest_discover_tests(test_joystick PROPERTIES LABELS unit SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" DISCOVERY_TIMEOUT 60)
# convoy-station --joystick: a device that is not there, and a bad mapping file, are
# exit code 2 naming the path (and the file, line and key), before any DDS.
add_test(NAME cli.station_joystick_missing COMMAND sh -c "$<TARGET_FILE:convoy-station> --no-security --joystick /dev/does-not-exist 2>&1; test $? -eq 2 && echo exit-2")
set_tests_properties(cli.station_joystick_missing PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "^convoy-station: --joystick /dev/does-not-exist: cannot open \\(No such file or directory\\)\nexit-2\n$")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/bad_joystick.yaml "speed: {axis: ABS_Y, inverted: true, full_speed: 2}\nsteer: {axis: ABS_RX, inverted: true, full_steer: 2}\ndeadman: BTN_TL\ndead_zone: 0.1\ntimeout_s: 0.5\n")
add_test(NAME cli.station_joystick_bad_config COMMAND sh -c "$<TARGET_FILE:convoy-station> --no-security --joystick /dev/does-not-exist --joystick-config ${CMAKE_CURRENT_BINARY_DIR}/bad_joystick.yaml 2>&1; test $? -eq 2 && echo exit-2")
set_tests_properties(cli.station_joystick_bad_config PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "bad_joystick.yaml:2: key 'steer.full_steer' = 2 is out of range; allowed \\[0.01, 0.8\\] rad\nexit-2")
