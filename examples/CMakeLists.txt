# examples/ — host programs built against predik::predik with the project
# warnings. Each example is listed explicitly (examples are products with
# names users type, not a glob); a listed source that does not exist yet is
# skipped so the tree builds while examples are being written.
#
#   predik_add_example(<executable name> <source file> [<more sources>...])

function(predik_add_example name source)
  if(NOT EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${source}")
    message(STATUS "predik: example ${name} skipped (${source} does not exist yet)")
    return()
  endif()
  add_executable(${name} ${source} ${ARGN})
  target_link_libraries(${name} PRIVATE predik::predik predik_warnings)
endfunction()

# The main demo: ./build/host/examples/predik_demo (README quick start).
predik_add_example(predik_demo predik_demo.cpp)

# CANopen master loop over SocketCAN or the in-process simulated drives
# (ports/; Linux only: socketcan.hpp). ./build/host/examples/predik_canopen_master
if(CMAKE_SYSTEM_NAME STREQUAL "Linux" AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/canopen_master/main.cpp")
  predik_add_example(predik_canopen_master canopen_master/main.cpp)
endif()
