#!/bin/sh
# Build every roomflow image in dependency order (base -> CPU stages; foam -> mesh, solve).
# Run from anywhere; the build context is the repository root.
set -eu
cd "$(dirname "$0")/.."
TAG="${TAG:-latest}"
docker build -f docker/base.Dockerfile -t "roomflow/base:$TAG" .
for service in sfm lift instance fit metrics synth; do
  docker build -f "docker/$service.Dockerfile" --build-arg "BASE_IMAGE=roomflow/base:$TAG" -t "roomflow/$service:$TAG" .
done
docker build -f docker/foam.Dockerfile -t "roomflow/foam:$TAG" .
for service in mesh solve; do
  docker build -f "docker/$service.Dockerfile" --build-arg "FOAM_IMAGE=roomflow/foam:$TAG" -t "roomflow/$service:$TAG" .
done
docker build -f docker/nerf.Dockerfile -t "roomflow/nerf:$TAG" .
docker build -f docker/segment.Dockerfile -t "roomflow/segment:$TAG" .
