# libFuzzer targets, one per reader of untrusted bytes, and the generator of their seed corpus
# (tests/fuzz/corpus/<target>/). Added by GALLOP_BUILD_FUZZERS=ON, which also instruments every
# library with -fsanitize=fuzzer-no-link,address,undefined; deploy/fuzz.sh builds and runs them.

# The upload assembler is compiled here from its source rather than by linking gallop_server,
# which would pull in gRPC, the generated protobuf code and the whole analysis chain.
add_library(gallop_fuzz_upload STATIC ${PROJECT_SOURCE_DIR}/server/ingest_stream.cc)
target_include_directories(gallop_fuzz_upload PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gallop_fuzz_upload PUBLIC gallop_io gallop_storage absl::status
                                                absl::statusor absl::strings absl::time)

function(gallop_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} absl::strings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

gallop_add_fuzzer(obj_fuzzer LIBS gallop_io)
gallop_add_fuzzer(pc2_fuzzer LIBS gallop_io)
gallop_add_fuzzer(ply_fuzzer LIBS gallop_io)
gallop_add_fuzzer(draco_frames_fuzzer LIBS gallop_io)
gallop_add_fuzzer(gltf_fuzzer LIBS gallop_io)
gallop_add_fuzzer(fbx_fuzzer LIBS gallop_io)
gallop_add_fuzzer(upload_assembler_fuzzer LIBS gallop_fuzz_upload)
gallop_add_fuzzer(motion_model_fuzzer LIBS gallop_similarity)
gallop_add_fuzzer(blob_codec_fuzzer LIBS gallop_storage)

# Every fuzz target, for `cmake --build --target gallop_fuzzers`.
add_custom_target(gallop_fuzzers DEPENDS obj_fuzzer pc2_fuzzer ply_fuzzer draco_frames_fuzzer
                                         gltf_fuzzer fbx_fuzzer upload_assembler_fuzzer
                                         motion_model_fuzzer
                                         blob_codec_fuzzer)

add_executable(make_corpus make_corpus.cc)
target_include_directories(make_corpus PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(make_corpus PRIVATE gallop_io gallop_storage gallop_similarity assimp::assimp)
