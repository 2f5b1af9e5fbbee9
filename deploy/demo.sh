#!/usr/bin/env bash
# The main job on embedded defaults, as a server round trip: installs the dependencies, builds
# Gallop (build/release), starts gallopd on a temporary database on a free loopback port,
# uploads the synthetic library with `gallop ingest`, and asks it, with `gallop query`, which
# stored animations move like two animations it has never seen: a body it holds no animation of
# (the horse, held out of the upload) in a new take (another variation seed) of a jump and of
# a head nod. The ranked tables should lead with the other bodies' jumps and head nods: motion,
# not shape. The server is stopped with SIGTERM and the temporary folder removed, whatever
# happens. Works as root on a fresh Debian 12 machine.
# Usage: deploy/demo.sh
set -euo pipefail
cd "$(dirname "$0")/.."

bash deploy/install-deps.sh
bash deploy/build.sh build/release
gallop=$PWD/build/release/client/gallop
gallopd=$PWD/build/release/server/gallopd
held_out=horse

work=$(mktemp -d -t gallop-demo.XXXXXX)
server_pid=""
cleanup() {
  if [[ -n $server_pid ]] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid"
    wait "$server_pid" || true
  fi
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

echo
echo "== Writing the synthetic library to $work/library"
"$gallop" synth --out "$work/library" --format objpc2 >/dev/null
library=()
for obj in "$work"/library/*.obj; do
  obj=$(basename "$obj")
  [[ $obj == "$held_out"-* ]] || library+=("$obj")
done
echo "${#library[@]} animations (every body but the $held_out, six motions each; two bending tubes)"

echo
echo "== Starting gallopd on a temporary database"
# The first model trains on its own once the whole library is stored (and is not retrained:
# the corpus will not grow), so every answer below comes from a model of the whole library.
"$gallopd" --listen 127.0.0.1:0 --db "$work/gallop.db" \
  --min-train-animations "${#library[@]}" --retrain-factor 0 --log-level warn \
  >"$work/gallopd.out" 2>"$work/gallopd.log" &
server_pid=$!
address=""
for _ in $(seq 600); do
  address=$(sed -n 's/^gallopd listening on //p' "$work/gallopd.out")
  [[ -n $address ]] && break
  if ! kill -0 "$server_pid" 2>/dev/null; then
    echo "gallopd exited at start:" >&2
    cat "$work/gallopd.log" >&2
    exit 1
  fi
  sleep 0.1
done
[[ -n $address ]] || { echo "gallopd printed no address within 60 s" >&2; exit 1; }
# The port is open at once; health turns SERVING when the database and the model are loaded.
for _ in $(seq 600); do
  "$gallop" health --server "$address" --quiet && break
  sleep 0.1
done
"$gallop" health --server "$address"
echo "gallopd (pid $server_pid) listening on $address"

echo
echo "== Uploading the library (gallop ingest: Draco-encoded on the client, analysed on the server)"
(cd "$work/library" && "$gallop" ingest --server "$address" --quiet "${library[@]}")

echo
echo "== Waiting for the server's first model (it trains on its own)"
for _ in $(seq 600); do
  if "$gallop" query --server "$address" --id 1 -k 1 --quiet >/dev/null 2>&1; then break; fi
  kill -0 "$server_pid" 2>/dev/null || { cat "$work/gallopd.log" >&2; exit 1; }
  sleep 0.5
done
"$gallop" query --server "$address" --id 1 -k 1 --quiet >/dev/null

echo
echo "== Two animations the server has never seen: the $held_out, new take (seed 3)"
"$gallop" synth --out "$work/unseen" --seed 3 --bodies "$held_out" --motions jump,head-nod \
  --no-tubes >/dev/null
for motion in jump head-nod; do
  echo
  (cd "$work/unseen" && "$gallop" query --server "$address" --quiet -k 8 "$held_out-$motion-syn.obj")
done

echo
echo "score: what the tables are ranked by, 0.85 x histogram + 0.15 x rho (the fused method);"
echo "histogram: how alike the per-frame strain histograms are along their best alignment;"
echo "rho: Smith-Waterman similarity of the key-frame label sequences (1 = same motion);"
echo "query/matched frames: the frames the local alignment covers in each animation."
echo "Against your own server: gallopd --db DB, then gallop ingest|query|list|show ... --server ADDR."
echo
echo "== Stopping gallopd (SIGTERM)"
kill -TERM "$server_pid"
wait "$server_pid"
server_pid=""
echo "stopped cleanly"
