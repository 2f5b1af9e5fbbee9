#!/usr/bin/env bash
# Configures and builds Gallop. Usage: deploy/build.sh [BUILD_DIR] [extra cmake args...]
# Default BUILD_DIR is build/release (Release). Uses Ninja when present.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir=${1:-build/release}
shift || true
generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
if [[ ! -f "$build_dir/CMakeCache.txt" ]]; then
  cmake -S . -B "$build_dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release "$@"
else
  cmake -S . -B "$build_dir" "$@" >/dev/null
fi
cmake --build "$build_dir" -j "$(nproc)"
