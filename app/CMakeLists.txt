# app: executables and, later, the runtime (task table, lock-free channels, profiler,
# mode state machine, the per-truck stack).
# The per-truck stack: one step function shared by the simulator and convoyd.
add_library(convoy_stack stack/src/truck_stack.cpp)
add_library(convoy::stack ALIAS convoy_stack)
target_include_directories(convoy_stack PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/stack/include)
target_link_libraries(convoy_stack PUBLIC convoy::control convoy::hal PRIVATE convoy_warnings)

add_executable(convoy-demo convoy_demo.cpp)
target_link_libraries(convoy-demo PRIVATE convoy::control convoy::config CLI11::CLI11 convoy_warnings)
