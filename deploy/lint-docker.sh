#!/usr/bin/env bash
# Lints deploy/Dockerfile with npm dockerfile-utils and deploy/docker-compose.yml with npm dclint
# (rules in deploy/dclint.yml), both installed at pinned versions into build/lint (npm install
# --prefix, nothing global). Exits non-zero when either reports anything, warnings included.
# Needs node and npm (deploy/install-deps.sh) and the npm registry.
set -euo pipefail
cd "$(dirname "$0")/.."
prefix=build/lint
dockerfile_utils_version=0.16.3
dclint_version=3.1.0
bin=$prefix/node_modules/.bin
if ! "$bin/dockerfile-utils" --version 2>/dev/null | grep -q "version $dockerfile_utils_version " ||
  ! "$bin/dclint" --version 2>/dev/null | grep -qx "$dclint_version"; then
  mkdir -p "$prefix"
  npm install --prefix "$prefix" --no-audit --no-fund --no-save \
    "dockerfile-utils@$dockerfile_utils_version" "dclint@$dclint_version" >/dev/null
fi

status=0
# dockerfile-utils exits 0 on warnings: any output is a finding.
report=$("$bin/dockerfile-utils" lint deploy/Dockerfile 2>&1) || status=1
if [[ -n "$report" ]]; then
  printf 'lint-docker: deploy/Dockerfile:\n%s\n' "$report" >&2
  status=1
fi
"$bin/dclint" --config deploy/dclint.yml --max-warnings 0 --color false \
  deploy/docker-compose.yml || status=1
if [[ $status -eq 0 ]]; then
  echo "lint-docker: deploy/Dockerfile (dockerfile-utils $dockerfile_utils_version) and" \
    "deploy/docker-compose.yml (dclint $dclint_version) are clean"
fi
exit $status
