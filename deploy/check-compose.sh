#!/usr/bin/env bash
# Validates deploy/docker-compose.yml and deploy/docker-compose.scale.yml with Debian 12's docker-compose (1.29), which needs no
# Docker engine for `config`: the file must keep to what that version understands. The image
# build itself needs an engine and is not checked here.
set -euo pipefail
cd "$(dirname "$0")/.."
for file in deploy/docker-compose.yml deploy/docker-compose.scale.yml; do
  docker-compose -f "$file" config -q
  # Debian 12's docker-compose accepts a top-level `name:` in `config` but not in `up`.
  if grep -q '^name:' "$file"; then
    echo "check-compose: $file has a top-level name:, which docker-compose 1.29 does not know" >&2
    exit 1
  fi
  echo "check-compose: $file is valid for $(docker-compose version --short)"
done
