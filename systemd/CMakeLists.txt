# systemd: the unit that boots convoyd, configured twice: for the install tree, and for
# the build tree so `systemd-analyze verify` can check it against a binary that exists.
include(GNUInstallDirs)
set(CONVOY_ETC_DIR ${CMAKE_INSTALL_FULL_SYSCONFDIR}/convoy)
set(CONVOYD_BIN ${CMAKE_INSTALL_FULL_BINDIR}/convoyd)
configure_file(convoyd.service.in ${CMAKE_CURRENT_BINARY_DIR}/install/convoyd.service @ONLY)

set(CONVOY_ETC_DIR ${PROJECT_SOURCE_DIR}/config)
set(CONVOYD_BIN $<TARGET_FILE:convoyd>)
configure_file(convoyd.service.in ${CMAKE_CURRENT_BINARY_DIR}/convoyd.service.build-tmp @ONLY)
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/build-tree/convoyd.service
     INPUT ${CMAKE_CURRENT_BINARY_DIR}/convoyd.service.build-tmp)

install(FILES ${CMAKE_CURRENT_BINARY_DIR}/install/convoyd.service DESTINATION lib/systemd/system)
install(FILES convoy.sysusers DESTINATION lib/sysusers.d RENAME convoy.conf)
