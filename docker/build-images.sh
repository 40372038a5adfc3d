#!/bin/sh
# Build every roomflow image in dependency order (base -> CPU stages; solve -> mesh).
# Run from anywhere; the build context is the repository root.
set -eu
cd "$(dirname "$0")/.."
TAG="${TAG:-latest}"
docker build -f docker/base.Dockerfile -t "roomflow/base:$TAG" .
for service in sfm lift instance fit metrics; do
  docker build -f "docker/$service.Dockerfile" --build-arg "BASE_IMAGE=roomflow/base:$TAG" -t "roomflow/$service:$TAG" .
done
docker build -f docker/solve.Dockerfile -t "roomflow/solve:$TAG" .
docker build -f docker/mesh.Dockerfile --build-arg "FOAM_IMAGE=roomflow/solve:$TAG" -t "roomflow/mesh:$TAG" .
docker build -f docker/nerf.Dockerfile -t "roomflow/nerf:$TAG" .
docker build -f docker/segment.Dockerfile -t "roomflow/segment:$TAG" .
