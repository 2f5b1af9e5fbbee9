#!/usr/bin/env bash
# What a user of the installed package gets: installs the build into a temporary prefix, checks
# the programs, man pages, headers and package files, then builds examples/compare.cc against
# the install twice, through find_package(Gallop) and through pkg-config, and runs both builds on
# two animations written by the installed gallop: same output, a rho and matched frame ranges.
# Usage: install_test.sh SOURCE_DIR BUILD_DIR VERSION
set -euo pipefail
src=$1 build=$2 version=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix

fail() {
  echo "FAIL: $*" >&2
  exit 1
}

cmake --install "$build" --prefix "$prefix" >"$work/install.log"

for program in gallop gallopd; do
  [[ -x $prefix/bin/$program ]] || fail "bin/$program not installed"
  out=$("$prefix/bin/$program" --version)
  [[ $out == "$program $version" ]] || fail "$program --version printed '$out'"
  [[ -s $prefix/share/man/man1/$program.1 ]] || fail "no man page for $program"
  grep -q "complete -o filenames -F _$program $program" \
    "$prefix/share/bash-completion/completions/$program" || fail "no bash completion for $program"
done
[[ -f $prefix/include/gallop/core/method.h ]] || fail "headers not under include/gallop/core"
[[ -f $prefix/include/gallop/core/io/read_any.h ]] || fail "core/io headers not installed"
# The libraries' header sets together are every header of core/, each at its path in the tree.
diff <(cd "$src" && find core -name '*.h' | sort) \
  <(cd "$prefix/include/gallop" && find core -name '*.h' | sort) >"$work/headers.diff" || {
  cat "$work/headers.diff"
  fail "the installed headers are not those of core/"
}
config=$(find "$prefix" -name GallopConfig.cmake)
[[ -n $config ]] || fail "no GallopConfig.cmake"
pc_dir=$(dirname "$(find "$prefix" -name gallop.pc)")
[[ -n $pc_dir ]] || fail "no gallop.pc"

"$prefix/bin/gallop" synth --out "$work/anim" --bodies horse,giraffe --motions gallop --no-tubes \
  --frames 32 >/dev/null
a=$work/anim/horse-gallop-syn.obj
b=$work/anim/giraffe-gallop-syn.obj
[[ -f $a && -f $b ]] || fail "gallop synth wrote $(ls "$work/anim")"

generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
cmake -S "$src/examples" -B "$work/examples" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" >"$work/configure.log" || {
  cat "$work/configure.log"
  fail "examples do not configure against the install"
}
cmake --build "$work/examples" >"$work/build.log" 2>&1 || {
  cat "$work/build.log"
  fail "examples do not build against the install"
}
"$work/examples/compare" "$a" "$b" >"$work/cmake.out"

# shellcheck disable=SC2046  # pkg-config prints one flag per word
c++ -std=c++20 -O2 "$src/examples/compare.cc" -o "$work/compare-pc" \
  $(PKG_CONFIG_PATH=$pc_dir pkg-config --cflags --libs gallop) || fail "pkg-config build failed"
"$work/compare-pc" "$a" "$b" >"$work/pc.out"

# The Python client, stubs included, where Debian's python3 finds it under the prefix; used from
# outside the source tree, it dials nothing (a bad address fails at the first call only).
if [[ -x /usr/bin/python3 ]] && command -v grpc_python_plugin >/dev/null; then
  stub=$(find "$prefix" -path '*/gallop/v1/gallop_pb2.py' | head -n 1)
  [[ -n $stub ]] || fail "Python client stubs not installed"
  site=${stub%/gallop/v1/gallop_pb2.py}
  [[ -f $site/gallop/client.py && -f $site/gallop/_rpc/error_details_pb2.py ]] ||
    fail "Python client not installed beside its stubs in $site"
  (cd "$work" && PYTHONPATH=$site /usr/bin/python3 -c \
    'import gallop, gallop.v1.gallop_pb2 as pb; gallop.Client("127.0.0.1:1"); print(pb.Animation.DESCRIPTOR.full_name)') \
    >"$work/python.out" || fail "the installed Python client does not import"
  grep -qx gallop.v1.Animation "$work/python.out" || fail "Python stubs printed $(cat "$work/python.out")"
fi

cat "$work/cmake.out"
grep -Eq '^rho (0|1|0\.[0-9]+), score [0-9.]+$' "$work/cmake.out" || fail "no rho line"
grep -Eq '^frames [0-9]+-[0-9]+ ~ [0-9]+-[0-9]+$' "$work/cmake.out" || fail "no matched frames"
cmp -s "$work/cmake.out" "$work/pc.out" || fail "the pkg-config build printed another result"
echo "PASS"
