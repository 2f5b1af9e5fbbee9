cmake_minimum_required(VERSION 3.25)
project(gallop VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GALLOP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GALLOP_BUILD_SERVER "Build gallopd and its storage (needs SQLite, libpq, OpenSSL, spdlog)" ON)
option(GALLOP_BUILD_TESTS "Build the tests under tests/ (needs GoogleTest)" ON)
option(GALLOP_BUILD_BENCHMARKS "Build the Google Benchmark programs under tests/bench" ON)
option(GALLOP_BUILD_INTEGRATION_TESTS "Build the tests labelled integration (they start gallopd and gallop)" ON)
if(GALLOP_BUILD_TESTS AND NOT GALLOP_BUILD_SERVER)
  message(FATAL_ERROR "GALLOP_BUILD_TESTS needs GALLOP_BUILD_SERVER (the tests cover the service)")
endif()
option(GALLOP_BUILD_FUZZERS "Build the libFuzzer targets under tests/fuzz (clang only; instruments every library for them)" OFF)

add_compile_options(-Wall -Wextra)
if(GALLOP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GALLOP_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "GALLOP_BUILD_FUZZERS needs clang (configure with CC=clang CXX=clang++)")
  endif()
  # Coverage instrumentation without libFuzzer's main(); only the fuzz targets link -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(absl REQUIRED)
find_package(draco REQUIRED)
# Debian libassimp-dev: the FBX reader (core/io/fbx.cc).
find_package(assimp REQUIRED)
find_package(OpenMP REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json REQUIRED)
# tinygltf (Debian libtinygltf-dev) is header-only as used here: core/io/tinygltf_impl.cc compiles
# it, so only the header is looked for (Debian's libtinygltf.so is not linked).
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
# FindProtobuf module (protobuf_generate, protobuf::libprotobuf); gRPC's CMake config.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
if(GALLOP_BUILD_SERVER)
  find_package(spdlog REQUIRED)
  find_package(SQLite3 REQUIRED)
  find_package(PostgreSQL REQUIRED)
  find_package(OpenSSL REQUIRED)
  # Debian's prometheus-cpp-dev: the metrics registry and text format (core) and the HTTP
  # endpoint of --metrics-listen (pull, over civetweb).
  find_package(prometheus-cpp CONFIG REQUIRED)
endif()
if(GALLOP_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
include(GNUInstallDirs)

# Generates the C++ messages of TARGET's .proto sources and, with GRPC, their service stubs, into
# PROTOC_OUT_DIR (default: the calling folder's binary dir). protoc's import root is the calling
# folder, so a proto's path below it is its name in descriptors and the path of its outputs.
# Generated code is not ours to keep warning-free: its sources compile without -Wunused-parameter.
function(gallop_protobuf_generate target)
  cmake_parse_arguments(ARG "GRPC" "PROTOC_OUT_DIR" "" ${ARGN})
  set(out_dir)
  if(ARG_PROTOC_OUT_DIR)
    set(out_dir PROTOC_OUT_DIR ${ARG_PROTOC_OUT_DIR})
  endif()
  protobuf_generate(TARGET ${target} LANGUAGE cpp ${out_dir} OUT_VAR generated)
  if(ARG_GRPC)
    protobuf_generate(TARGET ${target} LANGUAGE grpc ${out_dir} OUT_VAR stubs
      GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
      PLUGIN protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>)
    list(APPEND generated ${stubs})
  endif()
  list(FILTER generated INCLUDE REGEX "\\.cc$")
  set_source_files_properties(${generated} PROPERTIES COMPILE_OPTIONS "-Wno-unused-parameter")
endfunction()

# Adds to TARGET the messages and service stubs of PROTOS, .proto files named by their path below
# ROOT, a folder outside the tree (an installed package's protos), which is protoc's import root:
# each file keeps its upstream name in descriptors, and code includes "<path>.grpc.pb.h" from
# the calling folder's binary dir. (protobuf_generate names outputs after the path relative to
# the source folder, which for such files is not where protoc writes them.)
function(gallop_external_grpc_protos target)
  cmake_parse_arguments(ARG "" "ROOT" "PROTOS" ${ARGN})
  set(out ${CMAKE_CURRENT_BINARY_DIR})
  foreach(proto IN LISTS ARG_PROTOS)
    string(REGEX REPLACE "\\.proto$" "" stem ${proto})
    set(generated ${out}/${stem}.pb.cc ${out}/${stem}.pb.h ${out}/${stem}.grpc.pb.cc
                  ${out}/${stem}.grpc.pb.h)
    add_custom_command(OUTPUT ${generated}
      COMMAND protobuf::protoc --cpp_out=${out} --grpc_out=${out}
              --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin> -I${ARG_ROOT}
              ${ARG_ROOT}/${proto}
      DEPENDS ${ARG_ROOT}/${proto} protobuf::protoc gRPC::grpc_cpp_plugin
      COMMENT "Generating C++ of ${proto}" VERBATIM)
    target_sources(${target} PRIVATE ${generated})
    set_source_files_properties(${out}/${stem}.pb.cc ${out}/${stem}.grpc.pb.cc
                                PROPERTIES COMPILE_OPTIONS "-Wno-unused-parameter")
  endforeach()
  target_include_directories(${target} PUBLIC ${out})
endfunction()

add_subdirectory(core)
add_subdirectory(proto)
if(GALLOP_BUILD_SERVER)
  add_subdirectory(storage)
  add_subdirectory(server)
endif()
add_subdirectory(client)

if(GALLOP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GALLOP_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
add_subdirectory(clients/python)

include(cmake/install.cmake)
# The target graph for the layering check (tests/layering/layering_check.py), written once every
# target is defined.
include(cmake/layering.cmake)
