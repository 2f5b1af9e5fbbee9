#!/usr/bin/env bash
# The scaled topology of deploy/docker-compose.scale.yml as real processes on loopback, without
# Docker: a PostgreSQL server in a temporary folder, N gallopd replicas on it and Debian's nginx
# (deploy/nginx-grpc.conf, its upstream rewritten to the replicas' ports) in front. Then, through
# nginx only: health, `gallop ingest` of a small synthetic library, `gallop query`; and across
# replicas: an animation ingested on the first replica is ranked by the last one. Every process
# it started is stopped by pid and the folder removed, whatever happens.
# Usage: deploy/scale-local.sh BUILD_DIR [REPLICAS]   (REPLICAS >= 2, default 2)
# Needs: postgresql (initdb, pg_ctl), nginx-light; as root, the user postgres.
set -euo pipefail
cd "$(dirname "$0")/.."

build=$(realpath "${1:?usage: deploy/scale-local.sh BUILD_DIR [REPLICAS]}")
replicas=${2:-2}
((replicas >= 2)) || { echo "scale-local: REPLICAS must be >= 2" >&2; exit 2; }
gallop=$build/client/gallop
gallopd=$build/server/gallopd
pg_bin=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -1)
[[ -x $pg_bin/initdb ]] || { echo "scale-local: no PostgreSQL server binaries (apt-get install postgresql)" >&2; exit 77; }
command -v nginx >/dev/null || [[ -x /usr/sbin/nginx ]] || { echo "scale-local: no nginx (apt-get install nginx-light)" >&2; exit 77; }
nginx_bin=$(command -v nginx || echo /usr/sbin/nginx)

work=$(mktemp -d -t gallop-scale.XXXXXX)
chmod 0755 "$work"
run_as=()
if [[ $(id -u) -eq 0 ]]; then
  id postgres >/dev/null 2>&1 || { echo "scale-local: running as root needs the user postgres" >&2; exit 77; }
  run_as=(runuser -u postgres --)
fi
pids=()
pg_started=""
cleanup() {
  for pid in "${pids[@]}"; do
    if kill -0 "$pid" 2>/dev/null; then
      kill -TERM "$pid"
      wait "$pid" 2>/dev/null || true
    fi
  done
  [[ -n $pg_started ]] && "${run_as[@]}" "$pg_bin/pg_ctl" -D "$work/pg" -m fast -w stop >/dev/null 2>&1
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

echo "== PostgreSQL"
mkdir -p "$work/pg" "$work/run"
[[ ${#run_as[@]} -gt 0 ]] && chown postgres "$work/pg" "$work/run"
"${run_as[@]}" "$pg_bin/initdb" -D "$work/pg" -A trust -U gallop -E UTF8 --no-sync >"$work/initdb.log" 2>&1
pg_port=$(free_port)
"${run_as[@]}" "$pg_bin/pg_ctl" -D "$work/pg" -l "$work/run/pg.log" -w -t 60 \
  -o "-p $pg_port -k $work/run -c listen_addresses=127.0.0.1" start >/dev/null
pg_started=1
"${run_as[@]}" "$pg_bin/createdb" -h 127.0.0.1 -p "$pg_port" -U gallop gallop
db=postgresql://gallop@127.0.0.1:$pg_port/gallop
echo "PostgreSQL on 127.0.0.1:$pg_port"

echo "== $replicas gallopd replicas on $db"
addresses=()
for i in $(seq "$replicas"); do
  # Four uploads train the first model; no automatic retraining, so every replica serves it.
  "$gallopd" --listen 127.0.0.1:0 --db "$db" --min-train-animations 4 --retrain-factor 0 \
    --log-level warn >"$work/gallopd-$i.out" 2>"$work/gallopd-$i.log" &
  pids+=($!)
  address=""
  for _ in $(seq 600); do
    address=$(sed -n 's/^gallopd listening on //p' "$work/gallopd-$i.out")
    [[ -n $address ]] && break
    kill -0 "${pids[-1]}" 2>/dev/null || { cat "$work/gallopd-$i.log" >&2; exit 1; }
    sleep 0.1
  done
  [[ -n $address ]] || { echo "gallopd $i printed no address" >&2; exit 1; }
  for _ in $(seq 600); do "$gallop" health --server "$address" --quiet 2>/dev/null && break; sleep 0.1; done
  addresses+=("$address")
  echo "replica $i (pid ${pids[-1]}) on $address"
done

echo "== nginx (grpc_pass) in front"
balancer_port=$(free_port)
mkdir -p "$work/nginx"
awk -v port="$balancer_port" -v body="$work/nginx/body" -v servers="${addresses[*]}" '
  /^ *server gallopd-/ { next }
  /least_conn;/ { print; n = split(servers, s, " ");
                  for (i = 1; i <= n; ++i) printf "    server %s max_fails=1 fail_timeout=5s;\n", s[i];
                  next }
  /^ *listen 50051 http2;/ { printf "    listen 127.0.0.1:%s http2;\n", port; next }
  /client_body_temp_path/ { printf "  client_body_temp_path %s;\n", body; next }
  { print }
' deploy/nginx-grpc.conf >"$work/nginx/nginx.conf"
printf 'pid %s;\n' "$work/nginx/nginx.pid" >>"$work/nginx/nginx.conf"
"$nginx_bin" -t -q -p "$work/nginx" -c "$work/nginx/nginx.conf"
"$nginx_bin" -p "$work/nginx" -c "$work/nginx/nginx.conf" 2>"$work/nginx/error.log" &
pids+=($!)
balancer=127.0.0.1:$balancer_port
for _ in $(seq 100); do "$gallop" health --server "$balancer" --quiet 2>/dev/null && break; sleep 0.1; done
"$gallop" health --server "$balancer"

echo "== ingest and query through nginx"
"$gallop" synth --out "$work/library" --frames 16 --bodies pony,greyhound,giraffe \
  --motions walk,gallop --no-tubes >/dev/null
(cd "$work/library" && "$gallop" ingest --server "$balancer" --quiet \
  pony-walk-syn.obj pony-gallop-syn.obj greyhound-walk-syn.obj greyhound-gallop-syn.obj)
ranked=""
for _ in $(seq 600); do
  ranked=$("$gallop" query --server "$balancer" --id 1 -k 10 --json 2>/dev/null) && break
  sleep 0.2
done
[[ -n $ranked ]] || { echo "no query answer through nginx" >&2; cat "$work"/gallopd-*.log >&2; exit 1; }
echo "$ranked" | python3 -c 'import json, sys; r = json.load(sys.stdin)["results"]; print(len(r), "ranked through nginx"); assert len(r) == 4, r'

echo "== across replicas: ingest on replica 1, ranked by replica $replicas"
new_id=$(cd "$work/library" && "$gallop" ingest --server "${addresses[0]}" --quiet --json \
  giraffe-walk-syn.obj | python3 -c 'import json, sys; print(json.load(sys.stdin)["animations"][0]["id"])')
seen=""
for _ in $(seq 100); do
  if "$gallop" query --server "${addresses[-1]}" --id 1 -k 10 --json 2>/dev/null |
    python3 -c "import json, sys; r = json.load(sys.stdin)['results']; sys.exit(0 if any(x['id'] == $new_id for x in r) else 1)"; then
    seen=1
    break
  fi
  sleep 0.1
done
[[ -n $seen ]] || { echo "animation $new_id never reached replica $replicas" >&2; cat "$work"/gallopd-*.log >&2; exit 1; }
echo "animation $new_id, stored through replica 1, is ranked by replica $replicas"
echo "scale-local: OK ($replicas replicas behind nginx on $balancer)"
