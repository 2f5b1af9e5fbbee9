#!/usr/bin/env bash
# Replays the runtime stage of deploy/Dockerfile without a container engine: mmdebstrap builds a
# Debian 12 (bookworm) minbase tree, as debian:bookworm-slim is, with exactly the packages of
# deploy/runtime-packages.txt, adds the user gallop (uid/gid 10001, home /var/lib/gallop) and
# copies BUILD_DIR's gallopd and gallop to /usr/local/bin as the Dockerfile does. Then gallopd
# runs inside the tree (chroot, as uid 10001, with the image's GALLOP_DB and GALLOP_INSECURE)
# on a free loopback port, and the host's gallop passes a health check and one ingest against
# it. What this cannot check: the image build itself (docker build, layers, HEALTHCHECK and
# ENTRYPOINT handling), which needs an engine.
# Usage: deploy/replay-runtime.sh [BUILD_DIR] (default build/release). Needs root, mmdebstrap
# and the Debian mirror (deb.debian.org).
set -euo pipefail
cd "$(dirname "$0")/.."
source deploy/await-gallopd.sh
build_dir=${1:-build/release}
[[ $(id -u) -eq 0 ]] || {
  echo "replay-runtime: needs root (mmdebstrap --mode=root, chroot)" >&2
  exit 1
}
for program in "$build_dir/server/gallopd" "$build_dir/client/gallop"; do
  [[ -x $program ]] || {
    echo "replay-runtime: no $program; build first" >&2
    exit 1
  }
done
work=$(mktemp -d)
root=$work/root
server_pid=
cleanup() {
  [[ -n $server_pid ]] && kill "$server_pid" 2>/dev/null && wait "$server_pid" || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "replay-runtime: FAIL: $*" >&2
  [[ -f $work/gallopd.err ]] && cat "$work/gallopd.err" >&2
  exit 1
}

start=$SECONDS
packages=$(grep -v '^[[:space:]]*\(#\|$\)' deploy/runtime-packages.txt | paste -sd, -)
mmdebstrap --quiet --mode=root --variant=minbase --include="$packages" \
  --customize-hook='chroot "$1" groupadd --system --gid 10001 gallop' \
  --customize-hook='chroot "$1" useradd --system --uid 10001 --gid gallop --home-dir /var/lib/gallop --shell /usr/sbin/nologin gallop' \
  --customize-hook='chroot "$1" install -d -o gallop -g gallop -m 0750 /var/lib/gallop' \
  --customize-hook="copy-in $build_dir/server/gallopd $build_dir/client/gallop /usr/local/bin/" \
  bookworm "$root" http://deb.debian.org/debian >"$work/mmdebstrap.log" 2>&1 || {
  cat "$work/mmdebstrap.log" >&2
  fail "mmdebstrap"
}
tree_seconds=$((SECONDS - start))

# Every shared library resolves inside the tree: the package list is complete.
missing=$(chroot "$root" ldd /usr/local/bin/gallopd /usr/local/bin/gallop | grep 'not found' || true)
[[ -z $missing ]] || fail "libraries missing from the runtime packages: $missing"

# A private mount namespace gives the tree a /proc that disappears with gallopd.
unshare --mount --propagation private sh -c '
  mount -t proc proc "$1/proc" &&
  exec chroot --userspec=10001:10001 "$1" /usr/bin/env -i HOME=/var/lib/gallop \
    GALLOP_DB=/var/lib/gallop/gallop.db GALLOP_INSECURE=true \
    /usr/local/bin/gallopd --listen 127.0.0.1:0' sh "$root" \
  >"$work/gallopd.out" 2>"$work/gallopd.err" &
server_pid=$!
gallop=$build_dir/client/gallop
address=$(await_gallopd "$work/gallopd.out" "$server_pid" "$gallop") ||
  fail "gallopd did not start inside the tree or answer gallop health"
"$gallop" synth --out "$work/anim" --bodies horse --motions gallop --no-tubes --frames 16 \
  >/dev/null
"$gallop" ingest -q --server "$address" "$work/anim/horse-gallop-syn.obj" >/dev/null ||
  fail "ingest"
"$gallop" list --server "$address" | grep -q horse-gallop-syn || fail "list after the ingest"
# The database is the gallop user's, where the image keeps it.
[[ $(stat -c %u "$root/var/lib/gallop/gallop.db") == 10001 ]] ||
  fail "the database is not owned by uid 10001"
kill "$server_pid"
wait "$server_pid" || fail "gallopd did not exit 0 on SIGTERM"
server_pid=
echo "replay-runtime: the runtime tree ($(wc -w <<<"${packages//,/ }") packages, built in" \
  "${tree_seconds} s) runs gallopd as uid 10001: health and an ingest pass ($((SECONDS - start)) s)"
