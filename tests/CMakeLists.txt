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

# The OpenAPI examples (server/openapi_examples.json) against real runs: every stored
# example spec is run again with `gimbal run --no-cache` and its result compared with the
# stored one, wall-clock fields aside (tests/contract/make_examples.py --check; without
# --check the script rewrites the file). Registered here rather than in a
# tests/contract/CMakeLists.txt of its own, which another branch may add.
#
#   ctest --preset release -R examples_check --output-on-failure
if(TARGET gimbal)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME examples_check
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/contract/make_examples.py
                   --check --gimbal ${CMAKE_BINARY_DIR}/gimbal)
  set_tests_properties(examples_check PROPERTIES
                       LABELS unit
                       TIMEOUT 60
                       ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()

# deploy/gimbal.service checked by systemd-analyze verify and scored by
# systemd-analyze security --offline=true (tests/deploy/check_unit.sh; exits 77, skipped,
# only where systemd-analyze is missing or cannot run).
if(TARGET gimbal)
  add_test(NAME deploy_unit
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/check_unit.sh
                   ${CMAKE_BINARY_DIR}/gimbal)
  set_tests_properties(deploy_unit PROPERTIES LABELS unit TIMEOUT 60 SKIP_RETURN_CODE 77)
endif()

# docs/MODEL.md against the shared design page it copies (tests/docs/check_model.sh;
# skipped, 77, where ../shared is not beside the checkout).
add_test(NAME docs_model COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_model.sh)
set_tests_properties(docs_model PROPERTIES LABELS unit TIMEOUT 30 SKIP_RETURN_CODE 77)
