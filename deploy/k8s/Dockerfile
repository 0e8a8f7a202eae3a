# Image for deploy/k8s/indexed-job.yaml (and any container runtime):
#   docker build -f deploy/k8s/Dockerfile -t syncsweep:latest .
# Not built in this repository's CI (no container runtime there).
FROM rust:1-bookworm AS build
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY benches ./benches
RUN cargo build --release --locked --bin syncsweep

FROM debian:bookworm-slim
# libvulkan1: the Vulkan loader for the GPU engine (wgpu). The GPU driver's
# Vulkan ICD comes from the node: with the NVIDIA container toolkit it is
# mounted when the "graphics" capability is asked for.
RUN apt-get update \
 && apt-get install -y --no-install-recommends libvulkan1 \
 && rm -rf /var/lib/apt/lists/*
ENV NVIDIA_DRIVER_CAPABILITIES=compute,utility,graphics
COPY --from=build /src/target/release/syncsweep /usr/local/bin/syncsweep
COPY sweeps /usr/local/share/syncsweep/sweeps
CMD ["syncsweep", "--help"]
