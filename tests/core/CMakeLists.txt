# Core unit tests: one binary per module, label "unit".
foreach(t model ode taylor simulate hard variational history event section batch batch_tangent
    lyapunov spectrum stability shooting lu ihb continuation ihb_cont fractal basin torque batch_torque
    ihb_torque basin_torque basin_phase control)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.c)
    add_executable(test_${t} test_${t}.c)
    target_link_libraries(test_${t} PRIVATE gimbal_core)
    add_test(NAME core_${t} COMMAND test_${t})
    set_tests_properties(core_${t} PROPERTIES LABELS unit TIMEOUT 120)
  endif()
endforeach()
