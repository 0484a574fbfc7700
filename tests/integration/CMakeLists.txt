# Integration tests: Python 3 (standard library only) against a real `gimbal serve` on a
# free port, each with its own temporary database. Registered only once the server target
# exists, so that the tree configures before server/ lands.
#
#   ctest --test-dir build/it -L integration --output-on-failure
#   python3 tests/integration/test_service.py --gimbal build/it/gimbal    (one file)
if(TARGET gimbal)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  # name, timeout in seconds (each file takes a fraction of it on 2 cores)
  set(GB_INTEGRATION_TESTS
      service 90
      events 120
      cancel 90
      restart 480
      run 90
      accuracy 90
      stability 60
      tasks 300
      analyses 120
      ihb 180
      basin 120
      readme 120
      control 240
      mpi 360
      ops 60)
  list(LENGTH GB_INTEGRATION_TESTS n)
  math(EXPR last "${n} - 1")
  foreach(i RANGE 0 ${last} 2)
    math(EXPR j "${i} + 1")
    list(GET GB_INTEGRATION_TESTS ${i} name)
    list(GET GB_INTEGRATION_TESTS ${j} timeout)
    add_test(NAME integration_${name}
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py
                     --gimbal $<TARGET_FILE:gimbal>)
    set_tests_properties(integration_${name} PROPERTIES
                         LABELS integration
                         TIMEOUT ${timeout}
                         ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  endforeach()
  # without MPI at build time the file exits 77 with a message (skipped)
  set_tests_properties(integration_mpi PROPERTIES SKIP_RETURN_CODE 77)
endif()
