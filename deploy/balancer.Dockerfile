# The load balancer of deploy/docker-compose.scale.yml: Debian's nginx-light on top of the gallop
# image, so its health check asks a replica's gRPC health service through nginx itself.
FROM gallop:latest
USER root
RUN apt-get update \
 && apt-get install -y --no-install-recommends nginx-light \
 && rm -rf /var/lib/apt/lists/*
COPY deploy/nginx-grpc.conf /etc/nginx/nginx.conf
EXPOSE 50051
HEALTHCHECK --interval=10s --timeout=5s --start-period=20s --retries=3 \
  CMD gallop health --server 127.0.0.1:50051 --quiet
STOPSIGNAL SIGQUIT
ENTRYPOINT ["nginx", "-c", "/etc/nginx/nginx.conf"]
