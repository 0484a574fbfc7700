# Contract tests (label contract): the served OpenAPI document, as the build writes it to
# build/<preset>/openapi.json, checked by two off-the-shelf validators
# (@apidevtools/swagger-parser, @seriousme/openapi-schema-validator) and every example in
# it against its schema: tests/contract/validate_doc.mjs. The node modules are the ones
# pinned in tests/browser/package-lock.json (install: bash tests/node_modules.sh). The
# integration tests (tests/integration/harness.py) check every response they get against
# the same document with tests/contract/response_validator.mjs.
if(TARGET gimbal)
  find_program(GB_NODE NAMES node nodejs)
  if(NOT GB_NODE)
    set(GB_NODE node)
  endif()
  add_test(NAME contract_openapi
           COMMAND ${GB_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/validate_doc.mjs
                   ${CMAKE_BINARY_DIR}/openapi.json)
  set_tests_properties(contract_openapi PROPERTIES LABELS contract TIMEOUT 60)
endif()
