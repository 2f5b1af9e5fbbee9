#!/usr/bin/env bash
# Validates deploy/docker-compose.yml with Debian 12's docker-compose (1.29), which needs no
# Docker engine for `config`: the file must keep to what that version understands. The image
# build itself needs an engine and is not checked here.
set -euo pipefail
cd "$(dirname "$0")/.."
docker-compose -f deploy/docker-compose.yml config -q
echo "check-compose: deploy/docker-compose.yml is valid for $(docker-compose version --short)"
