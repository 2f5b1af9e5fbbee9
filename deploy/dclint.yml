# dclint (npm docker-compose linter) rules for deploy/docker-compose.yml, as deploy/lint-docker.sh
# runs it. Every rule is on at its default level except these:
rules:
  # The file already quotes ports, with double quotes like its other strings.
  require-quotes-in-ports: [2, { quoteType: "double" }]
  # `build` makes the image from this checkout and `image` names the result (gallop:latest), so
  # that `docker run gallop` and the compose service use the same local image; both are meant.
  no-build-and-image: 0
  # The tag names the image built locally from the checkout, not one pulled from a registry,
  # so there is no released version to pin it to.
  service-image-require-explicit-tag: 0
  # Debian 12's docker-compose (1.29), which deploy/check-compose.sh validates with, does not
  # know the top-level `name:`; the project name comes from the folder or `-p`.
  require-project-name-field: 0
