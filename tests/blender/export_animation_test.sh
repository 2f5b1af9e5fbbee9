#!/usr/bin/env bash
# Runs clients/blender/export_animation.py in a real headless Blender on a scene built by
# make_scene.py, then reads the export with the built gallop. Usage:
#   export_animation_test.sh BLENDER GALLOP SOURCE_DIR
# Checks: the OBJ + PC2 of a Wave-deformed grid has every frame (12) and vertex (169) and
# analyses; a keyframe range works; a topology change is refused naming the frame (exit 1); a
# usage error exits 2; the glTF export writes a binary glTF.
set -euo pipefail
blender=$1 gallop=$2 src=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
script=$src/clients/blender/export_animation.py
run_blender() { "$blender" --background --factory-startup "$@" >"$work/blender.log" 2>&1; }
fail() { echo "FAIL: $*"; cat "$work/blender.log"; exit 1; }

run_blender --python "$src/tests/blender/make_scene.py" -- "$work/scene.blend" ||
  fail "make_scene.py"

run_blender "$work/scene.blend" --python "$script" -- --object Sheet --out "$work/sheet" ||
  fail "objpc2 export"
grep -q "12 frames, 169 vertices, 288 faces" "$work/blender.log" || fail "export summary"
"$gallop" analyze --json "$work/sheet.obj" >"$work/sheet.json" || fail "gallop analyze"
grep -q '"frames": *12' "$work/sheet.json" || fail "12 frames in $(head -c 300 "$work/sheet.json")"
grep -q '"vertices": *169' "$work/sheet.json" || fail "169 vertices"

run_blender "$work/scene.blend" --python "$script" -- --object Sheet --out "$work/part" \
  --frames 3-7 || fail "frame range"
grep -q "5 frames" "$work/blender.log" || fail "frame range summary"

if run_blender "$work/scene.blend" --python "$script" -- --object Melting --out "$work/m"; then
  fail "a topology change was exported"
fi
grep -q "object 'Melting' frame 6" "$work/blender.log" || fail "topology message"

set +e
run_blender "$work/scene.blend" --python "$script" -- --out "$work/x"
code=$?
set -e
[[ $code -eq 2 ]] || fail "usage error exit $code, expected 2"

run_blender "$work/scene.blend" --python "$script" -- --object Sheet --out "$work/sheet" \
  --format gltf || fail "gltf export"
[[ $(head -c 4 "$work/sheet.glb") == glTF ]] || fail "not a binary glTF"
echo "PASS"
