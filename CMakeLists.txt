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
option(GALLOP_BUILD_BENCHMARKS "Build the Google Benchmark programs under tests/bench" ON)
option(GALLOP_BUILD_INTEGRATION_TESTS "Build the tests labelled integration (they start gallopd and gallop)" ON)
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
find_package(OpenMP REQUIRED)
find_package(PNG REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(GTest REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)
# FindProtobuf module (protobuf_generate, protobuf::libprotobuf); gRPC's CMake config.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)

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

add_subdirectory(core)
add_subdirectory(proto)
add_subdirectory(storage)
add_subdirectory(server)
add_subdirectory(client)

enable_testing()
add_subdirectory(tests)
if(GALLOP_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()
