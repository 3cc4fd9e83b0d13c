# app: executables and, later, the runtime (task table, lock-free channels, profiler,
# mode state machine, the per-truck stack).
# The per-truck stack: one step function shared by the simulator and convoyd.
add_library(convoy_stack stack/src/truck_stack.cpp stack/src/base_stack.cpp)
add_library(convoy::stack ALIAS convoy_stack)
target_include_directories(convoy_stack PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/stack/include)
target_link_libraries(convoy_stack PUBLIC convoy::control convoy::hal PRIVATE convoy_warnings)

add_executable(convoy-demo convoy_demo.cpp)
target_link_libraries(convoy-demo PRIVATE convoy::control convoy::config CLI11::CLI11 convoy_warnings)

# The lock-step simulator: scenarios, the run loop and its reports.
find_package(nlohmann_json REQUIRED)
add_library(convoy_sim sim/src/scenario.cpp sim/src/simulator.cpp sim/src/report.cpp)
add_library(convoy::sim ALIAS convoy_sim)
target_include_directories(convoy_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sim/include)
target_link_libraries(convoy_sim PUBLIC convoy::stack convoy::hal_mock nlohmann_json::nlohmann_json PRIVATE yaml-cpp convoy_warnings)

add_executable(convoy-sim convoy_sim.cpp)
target_link_libraries(convoy-sim PRIVATE convoy::sim convoy::config CLI11::CLI11 convoy_warnings)
