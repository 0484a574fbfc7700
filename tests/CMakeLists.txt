# Tests: one binary per core module and per server module (label unit), api tests
# (label api), integration tests against a daemon on a free port (label integration),
# the OpenAPI document checked by off-the-shelf validators (label contract).
# Benchmarks live in tests/bench and are run on demand through `gimbal bench`, never
# as tests.
foreach(dir core api server integration contract figures)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
