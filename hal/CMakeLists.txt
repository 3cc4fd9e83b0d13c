# hal: device types and interfaces; mock/ is the host-side simulated world behind them.
add_library(convoy_hal INTERFACE)
add_library(convoy::hal ALIAS convoy_hal)
target_include_directories(convoy_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

add_library(convoy_hal_mock mock/src/world.cpp mock/src/geometry.cpp mock/src/mock_vehicle.cpp)
add_library(convoy::hal_mock ALIAS convoy_hal_mock)
target_include_directories(convoy_hal_mock PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/mock/include)
target_link_libraries(convoy_hal_mock PUBLIC convoy::hal Eigen3::Eigen PRIVATE convoy_warnings)
