# The scaled topology: PostgreSQL with a volume, two gallopd replicas on it and nginx (gRPC
# load balancing, deploy/nginx-grpc.conf) in front, published on the host's loopback.
#   docker compose -f deploy/docker-compose.yml build      # the gallop image
#   docker compose -f deploy/docker-compose.scale.yml up -d --build
#   gallop list --server 127.0.0.1:50051
# A third replica: copy gallopd-2 as gallopd-3 and add it to the upstream in nginx-grpc.conf.
# deploy/scale-local.sh starts the same processes on loopback without Docker. No top-level
# `name:`, which Debian 12's docker-compose (1.29) does not know.

x-gallopd: &gallopd
  image: gallop:latest
  restart: unless-stopped
  init: true
  depends_on:
    postgres:
      condition: service_healthy
  environment:
    GALLOP_LOG_LEVEL: info
    # Every replica on the same database; the password is the one set for postgres below.
    GALLOP_DB: postgresql://gallop:gallop@postgres:5432/gallop
    # Automatic training happens on one replica at a time (an advisory lock); the others load
    # the model it commits.
    GALLOP_RETRAIN_FACTOR: "2"
  healthcheck:
    test: ["CMD-SHELL", "gallop health --server \"127.0.0.1:$${GALLOP_LISTEN##*:}\" --quiet"]
    interval: 10s
    timeout: 5s
    start_period: 30s
    retries: 3
  stop_grace_period: 30s

services:
  postgres:
    image: postgres:15
    restart: unless-stopped
    environment:
      POSTGRES_USER: gallop
      # Reachable only on the compose network; change it before publishing the port.
      POSTGRES_PASSWORD: gallop
      POSTGRES_DB: gallop
    volumes:
      - gallop-pg:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U gallop -d gallop"]
      interval: 5s
      timeout: 5s
      retries: 10

  gallopd-1: *gallopd
  gallopd-2: *gallopd

  balancer:
    build:
      context: ..
      dockerfile: deploy/balancer.Dockerfile
    image: gallop-balancer:latest
    restart: unless-stopped
    depends_on:
      gallopd-1:
        condition: service_healthy
      gallopd-2:
        condition: service_healthy
    # Plaintext, no tokens (the gallop image's --insecure): loopback only.
    ports:
      - "127.0.0.1:50051:50051"

volumes:
  gallop-pg:
