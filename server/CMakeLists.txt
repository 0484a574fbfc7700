# server: the gimbal program (daemon and CLI). Everything but main.c is the static
# library gimbal_server, so that tests can link the server's parts.

# server/openapi.json is checked (it must parse) and embedded at build time.
add_executable(gimbal_embed tools/embed.c)
target_link_libraries(gimbal_embed PRIVATE PkgConfig::JANSSON)
set(GB_OPENAPI_C ${CMAKE_CURRENT_BINARY_DIR}/openapi_json.c)
add_custom_command(
  OUTPUT ${GB_OPENAPI_C}
  COMMAND gimbal_embed ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json ${GB_OPENAPI_C} gb_openapi_json
  DEPENDS gimbal_embed ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json
  COMMENT "Checking and embedding server/openapi.json"
  VERBATIM)

file(GLOB GB_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
list(REMOVE_ITEM GB_SERVER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.c)
add_library(gimbal_server STATIC ${GB_SERVER_SOURCES} ${GB_OPENAPI_C})
target_include_directories(gimbal_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gimbal_server PUBLIC gimbal_api PkgConfig::MHD PkgConfig::SQLITE
                      PkgConfig::GNUTLS Threads::Threads)

add_executable(gimbal main.c)
target_compile_definitions(gimbal PRIVATE GB_VERSION="${PROJECT_VERSION}")
target_link_libraries(gimbal PRIVATE gimbal_server gimbal_bench)
# build/<preset>/gimbal, as the README says.
set_target_properties(gimbal PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
