#!/usr/bin/env bash
# The main job on embedded defaults: installs the dependencies, builds Gallop (build/release),
# writes the synthetic library and the two bending tubes into a temporary folder with
# `gallop synth`, analyses each animation with `gallop analyze` and prints one table row per
# animation. The temporary folder is removed on exit. Works as root on a fresh Debian 12.
# Usage: deploy/demo.sh [extra `gallop analyze` flags, e.g. --min-segment-voxels 20]
set -euo pipefail
cd "$(dirname "$0")/.."

bash deploy/install-deps.sh
bash deploy/build.sh build/release
gallop=build/release/client/gallop

work=$(mktemp -d -t gallop-demo.XXXXXX)
trap 'rm -rf "$work"' EXIT

echo
echo "== Writing the synthetic library to $work"
"$gallop" synth --out "$work" --format objpc2

echo
echo "== Analysing each animation (SPEC.md defaults${*:+; extra flags: $*})"
first=1
for obj in "$work"/*.obj; do
  if ((first)); then
    "$gallop" analyze --quiet --brief --brief-header "$@" "$obj"
    first=0
  else
    "$gallop" analyze --quiet --brief "$@" "$obj"
  fi
done
echo
echo "temporal: temporal segments; st: spatio-temporal segments (tiny: footprint below"
echo "max(4, triangles/1000)); nodes per graph: one count per key frame, or min/mean/max."
echo "Details of one animation: $gallop analyze PATH (or --json, --ply-out DIR, --png-out FILE)."
