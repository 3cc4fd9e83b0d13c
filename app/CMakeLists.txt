# app: executables and, later, the runtime (task table, lock-free channels, profiler,
# mode state machine, the per-truck stack).
add_executable(convoy-demo convoy_demo.cpp)
target_link_libraries(convoy-demo PRIVATE convoy::control convoy::config CLI11::CLI11 convoy_warnings)
