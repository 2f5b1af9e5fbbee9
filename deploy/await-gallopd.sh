# Sourced by the deploy scripts that start a gallopd on 127.0.0.1:0 in the background.
# await_gallopd OUT PID GALLOP: waits up to 30 s for the "gallopd listening on ADDRESS" line in
# the file OUT (gallopd's stdout) while process PID lives, then up to 30 s more for `GALLOP
# health` (the gallop binary to use) to report SERVING; prints ADDRESS. Returns 1 (printing
# nothing) when gallopd did not start, 2 when it started but never turned healthy.
await_gallopd() {
  local out=$1 pid=$2 gallop=$3 address=
  for _ in $(seq 300); do
    address=$(sed -n 's/^gallopd listening on //p' "$out")
    [[ -n $address ]] && break
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  [[ -n $address ]] || return 1
  # The port is open at once; health turns SERVING when the database and the model are loaded.
  for _ in $(seq 300); do
    "$gallop" health --server "$address" -q && break
    sleep 0.1
  done
  "$gallop" health --server "$address" -q || return 2
  echo "$address"
}
