#!/usr/bin/env bash
# Builds the Debian package from BUILD_DIR (default build/release) with CPack, installs it with
# dpkg, and uses it as a user would: both programs' --version and man pages, gallopd serving on
# a loopback port and answering `gallop health` and an ingest, and examples/compare.cc built
# against the installed CMake package. Removes the package again on exit. Needs root or sudo.
set -euo pipefail
cd "$(dirname "$0")/.."
source deploy/await-gallopd.sh
build_dir=${1:-build/release}
sudo_cmd=()
[[ $(id -u) -ne 0 ]] && sudo_cmd=(sudo)
work=$(mktemp -d)
server_pid=
cleanup() {
  [[ -n $server_pid ]] && kill "$server_pid" 2>/dev/null && wait "$server_pid" || true
  "${sudo_cmd[@]}" dpkg -r gallop >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "package-test: FAIL: $*" >&2
  exit 1
}

(cd "$build_dir" && cpack -G DEB >"$work/cpack.log") || {
  cat "$work/cpack.log"
  fail "cpack"
}
version=$(sed -n 's/^project(gallop VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)
deb=$build_dir/gallop_${version}_$(dpkg --print-architecture).deb
[[ -f $deb ]] || fail "no $deb"
"${sudo_cmd[@]}" dpkg -i "$deb" >"$work/dpkg.log" || {
  cat "$work/dpkg.log"
  fail "dpkg -i"
}

for program in gallop gallopd; do
  [[ $(command -v $program) == /usr/bin/$program ]] || fail "$program is not /usr/bin/$program"
  [[ $($program --version) == "$program $version" ]] || fail "$program --version"
  [[ -s /usr/share/man/man1/$program.1 ]] || fail "no man page for $program"
  [[ -s /usr/share/bash-completion/completions/$program ]] || fail "no completion for $program"
done

gallop synth --out "$work/anim" --bodies horse,giraffe --motions gallop --no-tubes --frames 32 \
  >/dev/null
# The match viewer's files are inside the binary: the installed gallop writes the whole page.
gallop rank "$work/anim/horse-gallop-syn.obj" "$work/anim" -q --html-out "$work/view" >/dev/null ||
  fail "gallop rank --html-out"
for file in index.html match_viewer.js three.js matches.js; do
  [[ -s $work/view/$file ]] || fail "gallop rank --html-out wrote no $file"
done
grep -q 'window.THREE' "$work/view/three.js" || grep -q 'var THREE' "$work/view/three.js" ||
  fail "three.js of the viewer defines no THREE"
gallopd --listen 127.0.0.1:0 --db "$work/gallop.db" --metrics-listen 127.0.0.1:0 \
  >"$work/gallopd.out" 2>"$work/gallopd.err" &
server_pid=$!
address=$(await_gallopd "$work/gallopd.out" "$server_pid" gallop) || {
  cat "$work/gallopd.err"
  fail "the installed gallopd did not start or answer gallop health"
}
gallop ingest --server "$address" "$work/anim/horse-gallop-syn.obj" >/dev/null || fail "ingest"
gallop list --server "$address" | grep -q horse-gallop-syn || fail "list does not show the ingest"
# The Prometheus endpoint (prometheus-cpp's shared libraries from the package's dependencies)
# counted that ingest.
metrics_port=$(sed -n 's/.*metrics listening on [^ ]*:\([0-9]*\).*/\1/p' "$work/gallopd.err")
[[ -n $metrics_port ]] || fail "the installed gallopd logged no metrics address"
exec 3<>"/dev/tcp/127.0.0.1/$metrics_port"
printf 'GET /metrics HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' >&3
grep -q '^gallop_rpc_requests_total{code="OK",rpc="Ingest"} 1' <&3 || fail "GET /metrics"
exec 3<&-
# The Python client the package installs, for Debian's python3, from outside the source tree.
(cd "$work" && /usr/bin/python3 -c 'import sys
from gallop import Client
sys.exit("horse-gallop-syn" not in [a.name for a in Client(sys.argv[1]).animations()])' \
  "$address") || fail "the installed Python client does not list the ingest"
kill "$server_pid"
wait "$server_pid" || fail "gallopd did not exit 0 on SIGTERM"
server_pid=

generator=()
command -v ninja >/dev/null && generator=(-G Ninja)
cmake -S examples -B "$work/examples" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$work/examples" >"$work/examples.log" 2>&1 || {
  cat "$work/examples.log"
  fail "examples/compare.cc against the installed package"
}
"$work/examples/compare" "$work/anim/horse-gallop-syn.obj" "$work/anim/giraffe-gallop-syn.obj" |
  grep -q '^rho ' || fail "compare printed no rho"
echo "package-test: $deb installs and works"
