# graspd container image. Build from the repository root:
#   docker build --network=host -f deploy/Dockerfile -t graspd:dev .
# There is no registry access on our build machines: make a base image offline with
#   debootstrap --variant=minbase bookworm /tmp/rootfs && tar -C /tmp/rootfs -c . | docker import - bookworm-local
# and pass it with --build-arg BASE=bookworm-local.
ARG BASE=debian:bookworm
FROM ${BASE} AS build
COPY scripts/install-deps.sh /src/scripts/install-deps.sh
RUN bash /src/scripts/install-deps.sh
COPY . /src
WORKDIR /src
RUN rm -rf build && cmake --preset release -G Ninja -DGRASPD_BUILD_TESTS=OFF && cmake --build build --target graspd graspctl

FROM ${BASE}
# Runtime libraries only (the -dev packages pull these in at build time).
RUN apt-get update -qq && apt-get install -y --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libpcl-io1.13 libpcl-features1.13 libpcl-filters1.13 \
      libpcl-segmentation1.13 libfcl0.7 libopencv-imgproc406 libspdlog1.10 libode8 libqhull-r8.0 \
    && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/bin/graspd /src/build/bin/graspctl /usr/local/bin/
COPY --from=build /src/models/zoo /models
EXPOSE 50051
USER 65534:65534
ENTRYPOINT ["/usr/local/bin/graspd", "--listen", "0.0.0.0:50051", "--models", "/models"]
