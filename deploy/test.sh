#!/usr/bin/env bash
# Installs the dependencies, builds Gallop and runs every test:
#   1. Release build, all tests (unit + integration; the PostgreSQL variants of the store tests
#      and gallopd_postgres_test start their own PostgreSQL server from the postgresql package,
#      as the user postgres when run as root);
#   2. the Debian package of that build, installed and used (deploy/package-test.sh), the
#      compose file checked by Debian's docker-compose (deploy/check-compose.sh), and the
#      Dockerfile and compose file linted (deploy/lint-docker.sh, npm dockerfile-utils and dclint);
#   2b. the container's runtime stage replayed without an engine (deploy/replay-runtime.sh:
#      mmdebstrap tree of the runtime packages, gallopd in it as uid 10001, health + ingest), a
#      step of its own as it downloads about 40 packages from the Debian mirror (2 to 5 min here);
#      GALLOP_SKIP_RUNTIME_REPLAY=1 leaves it out;
#   3. ASan + UBSan build, the unit tests;
#   4. clang libFuzzer build, every fuzz target for 8 s from its seed corpus (fails on a finding).
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh

bash deploy/build.sh build/release
(cd build/release && ctest --output-on-failure -j "$(nproc)" --timeout 900)
bash deploy/package-test.sh build/release
bash deploy/check-compose.sh
bash deploy/lint-docker.sh
[[ ${GALLOP_SKIP_RUNTIME_REPLAY:-0} == 1 ]] || bash deploy/replay-runtime.sh build/release

# -O1 -g1 (line tables) instead of RelWithDebInfo's -O2 -g -DNDEBUG: sanitizer reports keep
# their file and line, the tree compiles in about half the time, and without NDEBUG the asserts
# of the code and Eigen's index checks run. The integration tests, which -L unit does not run,
# are not built.
bash deploy/build.sh build/asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGALLOP_SANITIZE=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1" \
  -DGALLOP_BUILD_BENCHMARKS=OFF -DGALLOP_BUILD_INTEGRATION_TESTS=OFF
# Leaks inside libassimp are suppressed (tests/lsan_suppressions.txt says why).
lsan_suppressions="$PWD/tests/lsan_suppressions.txt"
(cd build/asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  LSAN_OPTIONS="suppressions=$lsan_suppressions:print_suppressions=0" \
  ctest --output-on-failure -j "$(nproc)" -L unit --timeout 900)

# The fuzz tree builds only the libraries the targets read with (core io, model, storage codecs,
# the upload assembler); deploy/fuzz.sh SECONDS runs longer sessions.
bash deploy/fuzz.sh 8
