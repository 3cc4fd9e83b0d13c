add_executable(bench_solver bench_solver.cpp)
target_link_libraries(bench_solver PRIVATE convoy::control convoy::config convoy_ipopt_ocp benchmark::benchmark convoy_warnings)

# The simulated LiDAR: one VLP-16 revolution in the column room.
add_executable(bench_lidar_sim bench_lidar_sim.cpp)
target_link_libraries(bench_lidar_sim PRIVATE convoy::lidar_sim benchmark::benchmark convoy_warnings)

# The neighbour mask against a chain of PCL CropBox filters: pcl_filters here only, the
# mask itself needs none (PCL_NO_PRECOMPILE: CropBox instantiates for our point type in
# this one file, a heavy compile).
add_executable(bench_perception bench_perception.cpp)
target_link_libraries(bench_perception PRIVATE convoy::perception convoy::perception_testing pcl_filters
                      benchmark::benchmark convoy_warnings)

# The local planner's select() on a 200 x 200 grid with scattered obstacles.
add_executable(bench_local_planner bench_local_planner.cpp)
target_link_libraries(bench_local_planner PRIVATE convoy::control benchmark::benchmark convoy_warnings)

# One period of Algorithm 1 (grid update, check, select, path follower) stage by stage and
# whole, beside the convoy solve and the stack step with and without an obstacle.
add_executable(bench_planner_cycle bench_planner_cycle.cpp)
target_link_libraries(bench_planner_cycle PRIVATE convoy::stack convoy::perception_testing benchmark::benchmark
                      convoy_warnings)

# The field log: a period's record encoded, a grid encoded, records written to a file.
add_executable(bench_fieldlog bench_fieldlog.cpp)
target_link_libraries(bench_fieldlog PRIVATE convoy::fieldlog nlohmann_json::nlohmann_json benchmark::benchmark convoy_warnings)
