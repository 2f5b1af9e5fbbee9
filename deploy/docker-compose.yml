# gallopd as a service: `docker compose -f deploy/docker-compose.yml up -d --build`, then
# `gallop list --server 127.0.0.1:50051` from the host (or `docker compose exec gallopd gallop
# list`). The database lives in the named volume gallop-data and survives `down`; `down -v`
# removes it. The project name comes from this folder (deploy); `-p NAME` sets another. No
# top-level `name:`, which Debian 12's docker-compose (1.29) does not know.

services:
  gallopd:
    image: gallop:latest
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    volumes:
      - gallop-data:/var/lib/gallop
    environment:
      GALLOP_LOG_LEVEL: info
      # GALLOP_TLS_CERT: /run/secrets/gallop-cert.pem
      # GALLOP_TLS_KEY: /run/secrets/gallop-key.pem
      # GALLOP_TOKEN_FILE: /run/secrets/gallop-tokens
      # GALLOP_THREADS: "4"
      # GALLOP_RETRAIN_FACTOR: "2"
      # GALLOP_METRICS_LISTEN: 0.0.0.0:9464
      # GALLOP_METRICS_ALLOW_REMOTE: "true"
    # Published on the host's loopback only: the image runs gallopd with --insecure (plaintext,
    # no tokens; see deploy/Dockerfile). Before publishing on other interfaces, configure TLS and
    # a token file (docs/api.md#authentication) and set GALLOP_INSECURE: "false"; with TLS the
    # health check below needs --tls-ca too.
    ports:
      - "127.0.0.1:50051:50051"
      # Prometheus metrics (with the two GALLOP_METRICS_ variables above): scrape
      # 127.0.0.1:9464/metrics from the host. Inside the container gallopd must bind 0.0.0.0 for
      # the published port to reach it, hence --metrics-allow-remote.
      # - "127.0.0.1:9464:9464"
    restart: unless-stopped
    # Through the standard gRPC health service (grpc.health.v1), as load balancers ask it.
    healthcheck:
      test: ["CMD-SHELL", "gallop health --server \"127.0.0.1:$${GALLOP_LISTEN##*:}\" --quiet"]
      interval: 30s
      timeout: 10s
      start_period: 30s
      retries: 3
    # tini as PID 1: forwards SIGTERM to gallopd and reaps children.
    init: true
    # gallopd's --shutdown-grace is 10 s; this leaves room to close the database cleanly.
    stop_grace_period: 30s

volumes:
  gallop-data:
