# Writes convoy_version.hpp with the project version and `git describe` of the source
# tree at build time (run by the convoy_version target on every build; the header is
# rewritten only when the text changes, so nothing rebuilds for nothing).
# -DSRC=<source dir> -DOUT=<header> -DVERSION=<project version>
execute_process(COMMAND git describe --always --dirty --tags WORKING_DIRECTORY ${SRC}
                OUTPUT_VARIABLE describe OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR NOT describe)
  set(describe "no-git")
endif()
set(text "#pragma once\n// Generated at build time by app/convoyd/version.cmake.\n#define CONVOY_VERSION \"${VERSION} (${describe})\"\n")
if(EXISTS ${OUT})
  file(READ ${OUT} old)
else()
  set(old "")
endif()
if(NOT old STREQUAL text)
  file(WRITE ${OUT} "${text}")
endif()
