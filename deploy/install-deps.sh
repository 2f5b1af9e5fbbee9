#!/usr/bin/env bash
# Installs every build, test and benchmark dependency from Debian 12 packages.
# Idempotent: packages already present are left alone; safe to run on every CI run.
# --build-only: what building needs, without the programs only tests run (Blender, Chromium,
# the fuzzing toolchain, docker-compose, mmdebstrap, pytest, the PostgreSQL server); the Docker image's
# build stage uses it.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git ca-certificates
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc grpc-proto
  libabsl-dev libeigen3-dev libdraco-dev libassimp-dev libsqlite3-dev libpq-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libtinygltf-dev libpng-dev zlib1g-dev libnauty2-dev
  clang-format openssl help2man libomp-dev prometheus-cpp-dev
  python3 python3-grpcio python3-protobuf python3-numpy draco
)
test_packages=(
  python3-networkx docker-compose clang libclang-rt-14-dev python3-pytest blender chromium
  libparasail-dev  # alignment_bench's comparison kernels only (optional in CMake)
  postgresql
  mmdebstrap  # deploy/replay-runtime.sh: the container's runtime stage without an engine
  nginx-light  # the gRPC load balancer of the scaled topology (deploy/scale-local.sh)
  linux-perf  # the ingest CPU profile of docs/benchmarks.md#service
)
[[ ${1:-} == --build-only ]] || packages+=("${test_packages[@]}")
# Node.js and npm install the match viewer's npm packages (client/viewer/package-lock.json) and
# run its page test; a Node.js that brings its own npm is left alone.
command -v npm >/dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if ((${#missing[@]})); then
  sudo_cmd=()
  [[ $(id -u) -ne 0 ]] && sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
