# api: JSON <-> core. Parse and validate job specs, canonical form, encode results.
add_library(gimbal_api STATIC
  problem.c
  spec.c
  canon.c
  result.c
)
target_include_directories(gimbal_api PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gimbal_api PUBLIC gimbal_core PkgConfig::JANSSON)
