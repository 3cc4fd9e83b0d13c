# systemd: the units that boot convoyd, each configured twice: for the install tree, and
# for the build tree so `systemd-analyze verify` and `security` can check them against a
# binary that exists (tests/CMakeLists.txt, systemd.*).
#   convoyd@.service       truck %i on the real HAL (vesc), with convoyd@.service.d/devices.conf
#   convoyd-mock@.service  truck %i on the mock HAL, for bench tests: the same sandbox
#   convoy-can@.service    brings up CAN interface %i before convoyd@
include(GNUInstallDirs)
find_program(CONVOY_IP_BIN ip PATHS /usr/sbin /sbin)
if(NOT CONVOY_IP_BIN)
  set(CONVOY_IP_BIN /usr/sbin/ip)  # iproute2's, on the truck
endif()

# configure_convoy_units(DIR ETC_DIR BIN): the three units and the drop-in into DIR.
function(configure_convoy_units dir etc_dir bin)
  set(CONVOY_ETC_DIR ${etc_dir})
  set(CONVOYD_BIN ${bin})
  set(IP_BIN ${CONVOY_IP_BIN})
  foreach(flavour real mock)
    if(flavour STREQUAL real)
      set(CONVOYD_UNIT_BASE convoyd)
      set(CONVOYD_HAL vesc)
      set(CONVOYD_WHAT "real HAL")
    else()
      set(CONVOYD_UNIT_BASE convoyd-mock)
      set(CONVOYD_HAL mock)
      set(CONVOYD_WHAT "mock HAL, bench tests")
    endif()
    set(CONVOYD_UNIT ${CONVOYD_UNIT_BASE}@.service)
    configure_file(${CMAKE_CURRENT_SOURCE_DIR}/convoyd@.service.in ${dir}.tmp/${CONVOYD_UNIT} @ONLY)
  endforeach()
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/convoy-can@.service.in ${dir}.tmp/convoy-can@.service @ONLY)
  # $<TARGET_FILE:convoyd> in the build tree's copies.
  foreach(unit convoyd@.service convoyd-mock@.service convoy-can@.service)
    file(GENERATE OUTPUT ${dir}/${unit} INPUT ${dir}.tmp/${unit})
  endforeach()
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/devices.conf ${dir}/convoyd@.service.d/devices.conf COPYONLY)
endfunction()

configure_convoy_units(${CMAKE_CURRENT_BINARY_DIR}/install ${CMAKE_INSTALL_FULL_SYSCONFDIR}/convoy
                       ${CMAKE_INSTALL_FULL_BINDIR}/convoyd)
configure_convoy_units(${CMAKE_CURRENT_BINARY_DIR}/build-tree ${PROJECT_SOURCE_DIR}/config $<TARGET_FILE:convoyd>)

set(unit_dir ${CMAKE_CURRENT_BINARY_DIR}/install)
install(FILES ${unit_dir}/convoyd@.service ${unit_dir}/convoyd-mock@.service ${unit_dir}/convoy-can@.service
        DESTINATION lib/systemd/system)
install(FILES ${unit_dir}/convoyd@.service.d/devices.conf DESTINATION lib/systemd/system/convoyd@.service.d)
install(FILES convoy.sysusers DESTINATION lib/sysusers.d RENAME convoy.conf)
