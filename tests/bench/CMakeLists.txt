add_executable(bench_solver bench_solver.cpp)
target_link_libraries(bench_solver PRIVATE convoy::control convoy::config convoy_ipopt_ocp benchmark::benchmark convoy_warnings)
