# The Python client (package `gallop`, clients/python/README.md): its stubs generated at build time
# into the build tree (never committed), its pytest suite against the real gallopd (label
# integration), and its install where Debian's /usr/bin/python3 finds it.
#
# Debian's python3 is used by path, not whatever `python3` is first on PATH: the grpcio, protobuf
# and numpy modules the client needs come as Debian packages for that interpreter.
set(GALLOP_PYTHON /usr/bin/python3 CACHE FILEPATH "Python interpreter of the Python client")
find_program(GALLOP_GRPC_PYTHON_PLUGIN grpc_python_plugin
             DOC "gRPC's Python plugin for protoc (Debian package protobuf-compiler-grpc)")
if(NOT EXISTS ${GALLOP_PYTHON} OR NOT GALLOP_GRPC_PYTHON_PLUGIN)
  message(STATUS "No ${GALLOP_PYTHON} or grpc_python_plugin: no Python client")
  return()
endif()

set(stubs_dir ${CMAKE_CURRENT_BINARY_DIR}/stubs)
set(stubs ${stubs_dir}/gallop/v1/gallop_pb2.py ${stubs_dir}/gallop/v1/gallop_pb2_grpc.py
          ${stubs_dir}/gallop/_rpc/status_pb2.py ${stubs_dir}/gallop/_rpc/error_details_pb2.py)
add_custom_command(OUTPUT ${stubs}
  COMMAND ${GALLOP_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/generate_stubs.py ${stubs_dir}
          --protoc $<TARGET_FILE:protobuf::protoc> --plugin ${GALLOP_GRPC_PYTHON_PLUGIN}
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/generate_stubs.py ${PROJECT_SOURCE_DIR}/proto/gallop/v1/gallop.proto
          ${PROJECT_SOURCE_DIR}/third_party/googleapis/google/rpc/status.proto
          ${PROJECT_SOURCE_DIR}/third_party/googleapis/google/rpc/error_details.proto
  COMMENT "Generating the Python stubs of gallop.proto" VERBATIM)
add_custom_target(gallop_python_stubs ALL DEPENDS ${stubs})

if(GALLOP_BUILD_TESTS AND GALLOP_BUILD_INTEGRATION_TESTS AND GALLOP_BUILD_SERVER)
  execute_process(COMMAND ${GALLOP_PYTHON} -c "import grpc, google.protobuf, numpy, pytest"
                  RESULT_VARIABLE python_modules_missing OUTPUT_QUIET ERROR_QUIET)
  if(python_modules_missing)
    message(STATUS "${GALLOP_PYTHON} lacks grpc, protobuf, numpy or pytest "
                   "(deploy/install-deps.sh installs them): no python_client_test")
  else()
    add_test(NAME python_client_test
      COMMAND ${GALLOP_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python_client_test PROPERTIES LABELS integration
      ENVIRONMENT "GALLOPD=$<TARGET_FILE:gallopd>;GALLOP_CLI=$<TARGET_FILE:gallop>;PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}:${stubs_dir};PYTHONDONTWRITEBYTECODE=1")
  endif()
endif()

# Where Debian's python3 looks under the prefix: dist-packages of python3 under /usr (as a .deb
# installs it), of python3.MINOR elsewhere (/usr/local/lib/python3.11/dist-packages).
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(python_dir lib/python3/dist-packages)
else()
  execute_process(COMMAND ${GALLOP_PYTHON} -c "import sys; print(f'{sys.version_info[0]}.{sys.version_info[1]}')"
                  OUTPUT_VARIABLE python_version OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(python_dir lib/python${python_version}/dist-packages)
endif()
set(GALLOP_PYTHON_INSTALL_DIR ${python_dir} CACHE STRING
    "Folder under the install prefix that receives the Python package gallop")
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/gallop ${stubs_dir}/gallop
        DESTINATION ${GALLOP_PYTHON_INSTALL_DIR} FILES_MATCHING PATTERN "*.py" PATTERN "*.pyi"
        PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/examples/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/python-examples)
