include(GoogleTest)

# One test executable per unit under tests/, discovered by CTest. Label "unit" tests run in the
# sanitizer configuration; "integration" tests start real processes.
function(gallop_add_test name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_LABEL)
    set(ARG_LABEL unit)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} gallop_test_support GTest::gtest GTest::gtest_main GTest::gmock)
  gtest_discover_tests(${name}
    PROPERTIES LABELS ${ARG_LABEL}
    ENVIRONMENT "GALLOP_SOURCE_DIR=${PROJECT_SOURCE_DIR};GALLOP_BINARY_DIR=${PROJECT_BINARY_DIR}"
    DISCOVERY_TIMEOUT 60)
endfunction()

add_library(gallop_test_support test_support.cc)
target_include_directories(gallop_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gallop_test_support PUBLIC gallop_types absl::status absl::statusor GTest::gmock)
target_compile_definitions(gallop_test_support PRIVATE GALLOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# A real PostgreSQL server for the tests of one process (tests of the PostgreSQL backend).
if(GALLOP_BUILD_SERVER)
  add_library(gallop_postgres_server postgres_server.cc)
  target_include_directories(gallop_postgres_server PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(gallop_postgres_server
                        PUBLIC gallop_test_support absl::status absl::statusor absl::strings
                        PRIVATE PostgreSQL::PostgreSQL)
endif()

gallop_add_test(test_support_test SOURCES test_support_test.cc)

# Every #include of a library follows the target graph: layering/layering_check.py reads the
# layering.json cmake/layering.cmake writes at configure time; core/'s headers each belong to one
# target's FILE_SET HEADERS (what it installs). layering_check_test runs the check on small trees.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME layering_check
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering/layering_check.py
          ${PROJECT_BINARY_DIR}/layering.json --skip tests --header-sets-cover core)
add_test(NAME layering_check_test
  COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/layering/layering_check_test.py)
set_tests_properties(layering_check layering_check_test PROPERTIES LABELS unit)

add_subdirectory(core)
add_subdirectory(client)
add_subdirectory(storage)
add_subdirectory(server)

# The install as a user gets it (tests/install/install_test.sh): needs the whole build.
if(GALLOP_BUILD_INTEGRATION_TESTS)
  add_test(NAME install_test
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/install_test.sh ${PROJECT_SOURCE_DIR}
            ${PROJECT_BINARY_DIR} ${PROJECT_VERSION})
  set_tests_properties(install_test PROPERTIES LABELS integration)

  # The scaled topology (deploy/scale-local.sh): PostgreSQL, two gallopd replicas and nginx on
  # loopback, ingest and query through nginx. Skipped (exit 77) without PostgreSQL or nginx.
  add_test(NAME scale_topology_test
    COMMAND bash ${PROJECT_SOURCE_DIR}/deploy/scale-local.sh ${PROJECT_BINARY_DIR} 2)
  set_tests_properties(scale_topology_test PROPERTIES LABELS integration SKIP_RETURN_CODE 77)

  # The Blender export script in a real headless Blender (deploy/install-deps.sh installs it).
  find_program(GALLOP_BLENDER blender)
  if(GALLOP_BLENDER)
    add_test(NAME blender_export_test
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/blender/export_animation_test.sh ${GALLOP_BLENDER}
              $<TARGET_FILE:gallop> ${PROJECT_SOURCE_DIR})
    set_tests_properties(blender_export_test PROPERTIES LABELS integration)
  else()
    message(STATUS "blender not found: blender_export_test is not built")
  endif()
endif()

if(GALLOP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
