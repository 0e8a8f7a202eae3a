# Image for deploy/k8s/indexed-job.yaml (and any container runtime), built from
# the repository root:
#   docker build -f deploy/k8s/Dockerfile -t syncsweep:latest .
#   podman build -f deploy/k8s/Dockerfile -t syncsweep:latest .
# The build context is the whole repository less what /.dockerignore leaves out
# (.git, target/, runs/, figures, ...), so every file the crate embeds
# (shaders/*.wgsl, assets/DejaVuSans.ttf) and every target Cargo.toml names
# (benches/engine.rs) is there. CI builds this file with buildah and runs the
# image (scripts/ci-deploy.sh; deploy/README.md says what that proves).
#
# RUST_IMAGE and RUNTIME_IMAGE only let a builder without access to Docker Hub
# substitute equivalent local base images (CI does); leave them as they are.
ARG RUST_IMAGE=rust:1-bookworm
ARG RUNTIME_IMAGE=debian:bookworm-slim

FROM ${RUST_IMAGE} AS build
WORKDIR /src
COPY . .
# The binary is copied out of target/ in the same step, so that a builder may keep target/ in
# a cache mount or volume (CI does) and the image still gets it.
RUN cargo build --release --locked --bin syncsweep \
 && cp target/release/syncsweep /usr/local/bin/syncsweep

FROM ${RUNTIME_IMAGE}
# libvulkan1: the Vulkan loader for the GPU engine (wgpu). The GPU driver's
# Vulkan ICD comes from the node: with the NVIDIA container toolkit it is
# mounted when the "graphics" capability is asked for. Without one the image
# runs the CPU engine (`--engine auto`).
RUN apt-get update \
 && apt-get install -y --no-install-recommends libvulkan1 \
 && rm -rf /var/lib/apt/lists/*
ENV NVIDIA_DRIVER_CAPABILITIES=compute,utility,graphics
COPY --from=build /usr/local/bin/syncsweep /usr/local/bin/syncsweep
COPY sweeps /usr/local/share/syncsweep/sweeps
CMD ["syncsweep", "--help"]
