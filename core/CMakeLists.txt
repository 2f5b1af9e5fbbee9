# core/: pure computation. Links Eigen, absl and (in io/ only) Draco; never gRPC, protobuf or SQLite.
# A folder of core/ is one target (io/, analysis/, similarity/, synthetic/); the flat core/ holds
# the small targets types, options, pipeline and method.

# Declares TARGET's headers, the ones installed with it under include/gallop/ at their path in
# this tree (code includes "core/analysis/strain.h"): FILES, or with FOLDER every header in that
# folder. The layering check (tests/layering/) reads them as the target's own.
function(gallop_headers target)
  cmake_parse_arguments(ARG "" "FOLDER" "FILES" ${ARGN})
  set(files ${ARG_FILES})
  if(ARG_FOLDER)
    file(GLOB folder_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${ARG_FOLDER}/*.h)
    list(APPEND files ${folder_files})
  endif()
  target_sources(${target} PUBLIC FILE_SET HEADERS BASE_DIRS ${PROJECT_SOURCE_DIR} FILES ${files})
endfunction()

add_library(gallop_types
  types.cc
  mesh_topology.cc
  crc32.cc
  status_util.cc
  openmp_wait_policy.cc
)
target_include_directories(gallop_types PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                                $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/gallop>)
target_link_libraries(gallop_types PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings absl::cord
                                          absl::span)
# The header-only pieces shared by every stage live with the types.
gallop_headers(gallop_types FILES types.h mesh_topology.h crc32.h status_util.h graph.h coding.h
                                  status_macros.h timing.h openmp_wait_policy.h)

# File and bitstream formats <-> DeformingMesh. The only library that includes Draco, assimp and tinygltf
# (compiled here, in io/tinygltf_impl.cc, from Debian's header-only libtinygltf-dev).
add_library(gallop_io
  io/file_util.cc
  io/obj.cc
  io/pc2.cc
  io/mdd.cc
  io/frame_stack.cc
  io/draco_frames.cc
  io/draco_header.cc
  io/ply.cc
  io/ply_reader.cc
  io/read_any.cc
  io/assimp_scene.cc
  io/fbx.cc
  io/gltf.cc
  io/gltf_accessor.cc
  io/gltf_animation.cc
  io/gltf_draco.cc
  io/gltf_scene.cc
  io/tinygltf_impl.cc
)
target_link_libraries(gallop_io PUBLIC gallop_types PRIVATE draco::draco assimp::assimp
                                                            OpenMP::OpenMP_CXX)
# tinygltf and nlohmann/json are header-only: their include folders, not their targets, so the
# installed gallop::io asks nothing of them (a static library exports its private targets).
target_include_directories(gallop_io PRIVATE ${DRACO_INCLUDE_DIRS} ${TINYGLTF_INCLUDE_DIR}
  $<TARGET_PROPERTY:nlohmann_json::nlohmann_json,INTERFACE_INCLUDE_DIRECTORIES>)
gallop_headers(gallop_io FOLDER io)

# The analysis (docs/method.md): strain, temporal and spatio-temporal segmentation, evolving graph.
add_library(gallop_analysis
  analysis/strain.cc
  analysis/strain_histograms.cc
  analysis/histogram_envelope.cc
  analysis/mesh_coarsening.cc
  analysis/temporal_segmentation.cc
  analysis/spatiotemporal_segmentation.cc
  analysis/evolving_graph.cc
)
# The per-frame evolving graph compares consecutive graphs by canonical form (graph_canonical.h).
target_link_libraries(gallop_analysis PUBLIC gallop_types PRIVATE gallop_similarity gallop_options OpenMP::OpenMP_CXX)
gallop_headers(gallop_analysis FOLDER analysis)
# analysis/strain.cc's Taubin filter has AVX2/AVX-512 clones next to the baseline one; without FMA
# contraction all of them round alike, so an analysis does not depend on the server's CPU.
set_source_files_properties(analysis/strain.cc PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

# Deterministic synthetic animations: jointed tube and skinned quadruped.
add_library(gallop_synthetic
  synthetic/tube.cc
  synthetic/quadruped.cc
  synthetic/quadruped_bodies.cc
  synthetic/quadruped_gait.cc
  synthetic/quadruped_rig.cc
  synthetic/library.cc
  synthetic/skinning.cc
  synthetic/variants.cc
)
target_link_libraries(gallop_synthetic PUBLIC gallop_types PRIVATE OpenMP::OpenMP_CXX)
gallop_headers(gallop_synthetic FOLDER synthetic)

# Similarity (docs/method.md): graph edit distance, cluster model, alignment and similarity.
add_library(gallop_similarity
  similarity/graph_edit_distance.cc
  similarity/graph_canonical.cc
  similarity/linear_assignment.cc
  similarity/alignment.cc
  similarity/alignment_bound.cc
  similarity/significance.cc
  similarity/motion_model.cc
  similarity/kmeans.cc
  similarity/pca.cc
)
# The bound scan's kernels: each instruction set in its own file with its own flag, chosen at run
# time (core/similarity/alignment_bound.h), so the rest of the build stays at the baseline ISA. Elsewhere the
# scan has no kernel and every bound is +infinity.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  target_sources(gallop_similarity PRIVATE similarity/alignment_bound_avx2.cc similarity/alignment_bound_sse41.cc)
  set_source_files_properties(similarity/alignment_bound_avx2.cc PROPERTIES COMPILE_OPTIONS -mavx2)
  set_source_files_properties(similarity/alignment_bound_sse41.cc PROPERTIES COMPILE_OPTIONS -msse4.1)
endif()
target_link_libraries(gallop_similarity PUBLIC gallop_types absl::synchronization absl::flat_hash_map PRIVATE gallop_options OpenMP::OpenMP_CXX)
gallop_headers(gallop_similarity FOLDER similarity)
# The edit distance searches count bits in their inner loops; without -mpopcnt std::popcount is a
# libgcc call. Every x86-64 CPU since 2008 (Nehalem, Barcelona) has the instruction.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  set_source_files_properties(similarity/graph_edit_distance.cc PROPERTIES COMPILE_OPTIONS "-mpopcnt")
endif()

# The option table (core/option_table.h): every option of a method with its key, range and help.
# Reads the option structs' definitions only, so the stages' checks can loop over it.
add_library(gallop_options option_table.cc)
target_link_libraries(gallop_options PUBLIC gallop_types absl::strings)
gallop_headers(gallop_options FILES option_table.h method_options.h)

# The analysis stages chained in one call, shared by the command line and the server.
add_library(gallop_pipeline analysis_pipeline.cc)
target_link_libraries(gallop_pipeline PUBLIC gallop_analysis PRIVATE gallop_options)
gallop_headers(gallop_pipeline FILES analysis_pipeline.h)

# Named method presets (docs/method.md#presets: thesis, graphs, fused, motion) over pipeline +
# model, and the histogram channel of their score.
add_library(gallop_method method.cc histogram_channel.cc)
target_link_libraries(gallop_method PUBLIC gallop_pipeline gallop_similarity gallop_options absl::strings)
gallop_headers(gallop_method FILES method.h histogram_channel.h)
