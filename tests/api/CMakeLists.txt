# api tests: spec validation, canonical form and numbers, result encoding (label api).
foreach(name spec result stability analyses ihb cancel basin torque torque_kinds control units partial
             checkpoint)
  add_executable(test_api_${name} test_${name}.c)
  target_link_libraries(test_api_${name} PRIVATE gimbal_api)
  add_test(NAME api_${name} COMMAND test_api_${name})
  set_tests_properties(api_${name} PROPERTIES LABELS api)
endforeach()
target_link_libraries(test_api_analyses PRIVATE Threads::Threads)
target_link_libraries(test_api_basin PRIVATE Threads::Threads PkgConfig::ZLIB)
target_link_libraries(test_api_control PRIVATE Threads::Threads)

# The field descriptions (api/desc.h) against the corpus of specs written by the
# validators they replaced, and against the core's checks.
add_executable(test_api_desc test_desc.c)
target_link_libraries(test_api_desc PRIVATE gimbal_api)
add_test(NAME api_desc COMMAND test_api_desc ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
set_tests_properties(api_desc PROPERTIES LABELS api)

# The simulate result written directly against the tree encoder, byte for byte, on the
# OpenAPI example and specs covering every block.
add_executable(test_api_stream test_stream.c)
target_link_libraries(test_api_stream PRIVATE gimbal_api)
add_test(NAME api_stream COMMAND test_api_stream
  ${PROJECT_SOURCE_DIR}/server/openapi_examples.json)
set_tests_properties(api_stream PROPERTIES LABELS api)

# Allocation failure injected at every allocation of small jobs of every kind (the
# project's own through --wrap, Jansson's through its allocator hooks).
add_executable(test_api_alloc_fail test_alloc_fail.c)
target_link_libraries(test_api_alloc_fail PRIVATE gimbal_api)
target_link_options(test_api_alloc_fail PRIVATE -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc)
add_test(NAME api_alloc_fail COMMAND test_api_alloc_fail)
set_tests_properties(api_alloc_fail PROPERTIES LABELS api TIMEOUT 600)
