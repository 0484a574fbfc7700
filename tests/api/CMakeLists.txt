# api tests: spec validation, canonical form and numbers, result encoding (label api).
foreach(name spec result stability analyses ihb)
  add_executable(test_api_${name} test_${name}.c)
  target_link_libraries(test_api_${name} PRIVATE gimbal_api)
  add_test(NAME api_${name} COMMAND test_api_${name})
  set_tests_properties(api_${name} PROPERTIES LABELS api)
endforeach()
