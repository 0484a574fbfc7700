# server: the gimbal program (daemon and CLI). Everything but main.c is the static
# library gimbal_server, so that tests can link the server's parts.

# The served OpenAPI document is put together at build time (api/openapi.c): the paths
# and result schemas of server/openapi.json, the spec schemas made from api/'s field
# descriptions, the examples of server/openapi_examples.json. It is written to
# build/<preset>/openapi.json (for the validators of tests/contract) and embedded.
add_executable(gimbal_openapi_gen tools/openapi_gen.c)
target_link_libraries(gimbal_openapi_gen PRIVATE gimbal_api)
set(GB_OPENAPI_JSON ${CMAKE_BINARY_DIR}/openapi.json)
set(GB_OPENAPI_INPUTS ${CMAKE_CURRENT_SOURCE_DIR}/openapi.json
    ${CMAKE_CURRENT_SOURCE_DIR}/openapi_examples.json)
add_custom_command(
  OUTPUT ${GB_OPENAPI_JSON}
  COMMAND gimbal_openapi_gen ${GB_OPENAPI_INPUTS} ${GB_OPENAPI_JSON}
  DEPENDS gimbal_openapi_gen ${GB_OPENAPI_INPUTS}
  COMMENT "Putting the OpenAPI document together"
  VERBATIM)
add_executable(gimbal_embed tools/embed.c)
target_include_directories(gimbal_embed PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(gimbal_embed PRIVATE PkgConfig::JANSSON)
set(GB_OPENAPI_C ${CMAKE_CURRENT_BINARY_DIR}/openapi_json.c)
add_custom_command(
  OUTPUT ${GB_OPENAPI_C}
  COMMAND gimbal_embed ${GB_OPENAPI_JSON} ${GB_OPENAPI_C} gb_openapi_json
  DEPENDS gimbal_embed ${GB_OPENAPI_JSON}
  COMMENT "Checking and embedding the OpenAPI document"
  VERBATIM)

# The dashboard (server/dashboard/) is embedded at build time too, so that the program
# serves the page it was built with from any working directory (server/static.h).
add_executable(gimbal_embed_files tools/embed_files.c)
target_include_directories(gimbal_embed_files PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(gimbal_embed_files PRIVATE PkgConfig::GNUTLS)
file(GLOB GB_DASHBOARD_FILES LIST_DIRECTORIES false CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/*.html ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/*.css
     ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/*.js ${CMAKE_CURRENT_SOURCE_DIR}/dashboard/*.svg)
list(SORT GB_DASHBOARD_FILES)
set(GB_DASHBOARD_C ${CMAKE_CURRENT_BINARY_DIR}/dashboard_files.c)
add_custom_command(
  OUTPUT ${GB_DASHBOARD_C}
  COMMAND gimbal_embed_files ${GB_DASHBOARD_C} ${GB_DASHBOARD_FILES}
  DEPENDS gimbal_embed_files ${GB_DASHBOARD_FILES}
  COMMENT "Embedding server/dashboard/"
  VERBATIM)

file(GLOB GB_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
list(REMOVE_ITEM GB_SERVER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/main.c
     ${CMAKE_CURRENT_SOURCE_DIR}/mpirun.c)
add_library(gimbal_server STATIC ${GB_SERVER_SOURCES} ${GB_OPENAPI_C} ${GB_DASHBOARD_C})
target_include_directories(gimbal_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gimbal_server PUBLIC gimbal_api PkgConfig::MHD PkgConfig::SQLITE
                      PkgConfig::GNUTLS Threads::Threads)

# `gimbal run --mpi` in a library of its own, so that only the program links MPI.
add_library(gimbal_mpi STATIC mpirun.c)
target_link_libraries(gimbal_mpi PUBLIC gimbal_server)
if(GB_HAVE_MPI)
  target_compile_definitions(gimbal_mpi PRIVATE GB_HAVE_MPI=1)
  target_link_libraries(gimbal_mpi PRIVATE gb_mpi_dep)
endif()

add_executable(gimbal main.c)
target_compile_definitions(gimbal PRIVATE GB_VERSION="${PROJECT_VERSION}")
target_link_libraries(gimbal PRIVATE gimbal_server gimbal_mpi gimbal_bench)
# build/<preset>/gimbal, as the README says.
set_target_properties(gimbal PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
