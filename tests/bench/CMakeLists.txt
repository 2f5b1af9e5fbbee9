find_package(benchmark REQUIRED)

# Smith-Waterman scan of one query against 100 000 stored label sequences: the scalar score, the
# SIMD bound scan and, when Debian's libparasail-dev is installed, parasail's kernels beside them
# (the benchmark only; nothing else links parasail).
add_executable(alignment_bench alignment_bench.cc)
target_link_libraries(alignment_bench PRIVATE gallop_similarity gallop_analysis benchmark::benchmark
  OpenMP::OpenMP_CXX)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(PARASAIL QUIET IMPORTED_TARGET parasail-1)
endif()
if(PARASAIL_FOUND)
  target_link_libraries(alignment_bench PRIVATE PkgConfig::PARASAIL)
  target_compile_definitions(alignment_bench PRIVATE GALLOP_HAVE_PARASAIL)
else()
  message(STATUS "parasail not found: alignment_bench runs without its comparison kernels")
endif()

# LabelIndex::Search on 10 000 and 100 000 random stored sequences: the exact cascade against the
# brute force.
add_executable(label_index_bench label_index_bench.cc)
target_link_libraries(label_index_bench PRIVATE gallop_server benchmark::benchmark)

# Draco decode/encode of the 48-frame horse-gallop animation (shared data; skips when absent).
add_executable(draco_decode_bench draco_decode_bench.cc)
target_link_libraries(draco_decode_bench PRIVATE gallop_io gallop_test_support benchmark::benchmark)

# Graph edit distance: exact / beam / bipartite on random graphs; --matrix runs the key-frame GED
# matrix of the real and synthetic animations; --dump-pairs feeds ged_networkx.py.
add_executable(ged_bench ged_bench.cc)
target_link_libraries(ged_bench PRIVATE gallop_similarity gallop_pipeline gallop_method gallop_io gallop_synthetic benchmark::benchmark)
target_compile_definitions(ged_bench PRIVATE GALLOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Analysis stages: strain, spatio-temporal segmentation and evolving graph on horse-gallop (shared
# data; skips when absent), temporal segmentation of a synthetic 1500 x 1200 sequence.
add_executable(analysis_bench analysis_bench.cc)
target_link_libraries(analysis_bench PRIVATE gallop_analysis gallop_io gallop_test_support benchmark::benchmark)

# Retrieval quality of the methods (core/method.h) against the strain-histogram DTW baseline:
# a tuning and a held-out part (retrieval_parts.h), transformed queries; prints P@1 / MRR / shape
# tables for both parts and the shape-robustness curves of the real clips.
add_executable(retrieval_bench retrieval_bench.cc retrieval_parts.cc)
target_link_libraries(retrieval_bench PRIVATE gallop_method gallop_io gallop_synthetic OpenMP::OpenMP_CXX)
target_compile_definitions(retrieval_bench PRIVATE GALLOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# gallopd end to end over loopback: horse-gallop ingest against the decode floor, query latency
# with 10 000 stored animations (1 and 8 clients), peak server memory. A program, not a test.
# Benchmark corpora: real uploads analysed by a real gallopd, then synthetic rows with their
# statistics written straight into the store (synthetic_corpus.h).
add_library(gallop_bench_corpus STATIC synthetic_corpus.cc corpus_seed.cc)
target_link_libraries(gallop_bench_corpus PUBLIC gallop_gallopd_harness gallop_storage gallop_similarity
  gallop_method gallop_io absl::strings)

# Writes a database of N animations for service_bench --prepared-db. A program, not a test.
add_executable(bulk_corpus bulk_corpus.cc)
target_link_libraries(bulk_corpus PRIVATE gallop_bench_corpus gallop_test_support)
target_compile_definitions(bulk_corpus PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>")
add_dependencies(bulk_corpus gallopd)

add_executable(service_bench service_bench.cc)
target_link_libraries(service_bench PRIVATE gallop_bench_corpus gallop_gallopd_harness gallop_storage gallop_method gallop_similarity
  gallop_io absl::strings)
target_compile_definitions(service_bench PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>")
add_dependencies(service_bench gallopd)

# Replicas on one PostgreSQL: ingest throughput with 1-3 replicas, query latency through nginx,
# visibility delay between replicas. A program, not a test.
add_executable(replicas_bench replicas_bench.cc)
target_link_libraries(replicas_bench PRIVATE gallop_gallopd_harness gallop_postgres_server
  gallop_synthetic absl::strings)
target_compile_definitions(replicas_bench PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>"
  GALLOP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(replicas_bench gallopd)

# gallopd load and soak over loopback: mixed ingest / delete / query / list / get from N clients
# for a set time; status codes, p50/p99 per call kind, server RSS, threads and descriptors over
# time. A program, not a test.
add_executable(soak_bench soak_bench.cc)
target_link_libraries(soak_bench PRIVATE gallop_gallopd_harness absl::strings)
target_compile_definitions(soak_bench PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>")
add_dependencies(soak_bench gallopd)

# The benchmark corpus writer against a real gallopd (no shared data needed).
if(GALLOP_BUILD_INTEGRATION_TESTS)
  gallop_add_test(synthetic_corpus_test SOURCES synthetic_corpus_test.cc
    LIBS gallop_bench_corpus LABEL integration)
  target_compile_definitions(synthetic_corpus_test PRIVATE GALLOPD_PATH="$<TARGET_FILE:gallopd>")
  add_dependencies(synthetic_corpus_test gallopd)
endif()
