#!/usr/bin/env bash
# Derives the runtime package list of the container image from the binaries themselves: every
# shared library `ldd` says a binary loads, mapped to the Debian package that ships it with
# `dpkg -S`. Prints the packages, sorted, one per line.
#   deploy/runtime-packages.sh BINARY...
#   deploy/runtime-packages.sh --check LIST BINARY...   exit 1 unless LIST (# comments allowed)
#                                                        names exactly those packages
# The Dockerfile's build stage runs the --check form on the freshly built gallopd and gallop,
# so the image build fails as soon as deploy/runtime-packages.txt goes stale.
set -euo pipefail

check=""
if [[ ${1:-} == --check ]]; then
  check=$2
  shift 2
fi
(($#)) || { echo "usage: $0 [--check LIST] BINARY..." >&2; exit 2; }

# dpkg knows each file under the path its package installed it at; with Debian 12's merged
# /usr, ldd may report the /lib or the /usr/lib spelling of it, so try both and the real path.
package_of() {
  local lib=$1 candidate owner
  for candidate in "$lib" "$(readlink -f "$lib")" "/usr$lib" "${lib#/usr}"; do
    if owner=$(dpkg -S "$candidate" 2>/dev/null); then
      # "libfoo1:amd64: /path" or "pkg-a, pkg-b: /path": the first package, no architecture.
      owner=${owner%%: /*}
      owner=${owner%%,*}
      echo "${owner%%:*}"
      return 0
    fi
  done
  echo "runtime-packages: no package ships $lib" >&2
  return 1
}

libs=$(for binary in "$@"; do
  [[ -x $binary ]] || { echo "runtime-packages: $binary: not an executable" >&2; exit 1; }
  if ldd "$binary" | grep -q 'not found'; then
    echo "runtime-packages: $binary: missing libraries:" >&2
    ldd "$binary" | grep 'not found' >&2
    exit 1
  fi
  # "libz.so.1 => /lib/x86_64-linux-gnu/libz.so.1 (0x...)" and "/lib64/ld-linux-x86-64.so.2
  # (0x...)"; linux-vdso has no file.
  ldd "$binary" | awk '$2 == "=>" && $3 ~ /^\// {print $3} $1 ~ /^\// {print $1}'
done | sort -u)

packages=$(for lib in $libs; do package_of "$lib"; done | sort -u)

if [[ -z $check ]]; then
  echo "$packages"
  exit 0
fi
listed=$(grep -v '^[[:space:]]*\(#\|$\)' "$check" | tr -s '[:space:]' '\n' | sed '/^$/d' | sort -u)
if [[ $listed != "$packages" ]]; then
  echo "runtime-packages: $check differs from what the binaries load (< listed, > needed):" >&2
  diff <(echo "$listed") <(echo "$packages") >&2 || true
  exit 1
fi
echo "runtime-packages: $check matches the libraries of $*"
