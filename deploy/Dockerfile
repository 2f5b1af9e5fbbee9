# syntax=docker/dockerfile:1
# The Gallop service image: gallopd on Debian 12, plus the gallop command line (the health check
# uses it; `docker exec` users get the remote commands).
#
#   docker build -f deploy/Dockerfile -t gallop .       (from the repository root)
#   docker run -p 127.0.0.1:50051:50051 -v gallop-data:/var/lib/gallop gallop
#   deploy/docker-compose.yml does both, with a health check.
#
# Stage 1 builds with the very scripts CI runs (deploy/install-deps.sh, deploy/build.sh), so the
# image cannot drift from what the tests cover. Stage 2 is debian:bookworm-slim with only the
# shared libraries the two binaries load: deploy/runtime-packages.txt, which stage 1 checks
# against `ldd` of the fresh binaries (deploy/runtime-packages.sh --check).

FROM debian:bookworm AS build
WORKDIR /src
# The dependencies first, in a layer of their own: a change to the sources rebuilds from here on
# and reuses the installed packages.
COPY deploy/install-deps.sh deploy/install-deps.sh
RUN bash deploy/install-deps.sh --build-only
COPY . .
# The build dir lives outside /src, so a host's build/ (were it not excluded by .dockerignore)
# could never be picked up as a stale CMake cache. Benchmarks are not part of the product; the
# tests are built, as in CI, but not run here (no server may listen inside `docker build` on
# every builder).
RUN bash deploy/build.sh /build/release -DGALLOP_BUILD_BENCHMARKS=OFF \
 && bash deploy/runtime-packages.sh --check deploy/runtime-packages.txt \
      /build/release/server/gallopd /build/release/client/gallop

FROM debian:bookworm-slim AS runtime
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
COPY deploy/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && grep -v '^[[:space:]]*\(#\|$\)' /tmp/runtime-packages.txt \
      | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt
# A fixed uid, so a bind-mounted database folder can be chowned to it on the host.
RUN groupadd --system --gid 10001 gallop \
 && useradd --system --uid 10001 --gid gallop --home-dir /var/lib/gallop \
      --shell /usr/sbin/nologin gallop \
 && install -d -o gallop -g gallop -m 0750 /var/lib/gallop
COPY --from=build /build/release/server/gallopd /build/release/client/gallop /usr/local/bin/

USER gallop
WORKDIR /var/lib/gallop
VOLUME ["/var/lib/gallop"]
EXPOSE 50051
# gallopd reads GALLOP_<FLAG> when the flag is not given: these equal
# `gallopd --listen 0.0.0.0:50051 --db /var/lib/gallop/gallop.db --insecure`, and `docker run
# gallop --threads 4` still works (a flag given twice would be an error).
# --insecure: inside the container gallopd must listen on 0.0.0.0 to be reachable through the
# published port, and gallopd refuses a non-loopback address without TLS and tokens. The image
# serves plaintext without authentication, so publish the port on loopback only
# (-p 127.0.0.1:50051:50051, as docker-compose.yml does). To expose it to other machines, mount
# a certificate, key and token file and set GALLOP_TLS_CERT, GALLOP_TLS_KEY and
# GALLOP_TOKEN_FILE (docs/api.md#authentication); tokens are enforced whenever a token file is
# given, --insecure or not.
ENV GALLOP_LISTEN=0.0.0.0:50051 \
    GALLOP_DB=/var/lib/gallop/gallop.db \
    GALLOP_INSECURE=true
# On the port of GALLOP_LISTEN, whatever it is set to. The shell expands ${GALLOP_LISTEN##*:} when
# the check runs (Docker substitutes no variables in HEALTHCHECK); dockerfile-utils reads it as
# a build-time substitution with a modifier Docker would not know, hence the ignore comment.
# dockerfile-utils: ignore
HEALTHCHECK --interval=30s --timeout=10s --start-period=30s --retries=3 \
  CMD gallop health --server "127.0.0.1:${GALLOP_LISTEN##*:}" --quiet
# SIGTERM makes gallopd drain in-flight requests for --shutdown-grace (10 s) and close the
# database; `docker stop -t 30` leaves it the time.
STOPSIGNAL SIGTERM
ENTRYPOINT ["gallopd"]
