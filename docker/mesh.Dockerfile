# roomflow mesh worker: blockMesh + snappyHexMesh + checkMesh on the scene's CFD surfaces (MPI).
# Needs OpenFOAM, so it builds FROM the solve image (docker/solve.Dockerfile: Debian bookworm,
# OpenFOAM v1912, openmpi), which already holds the whole roomflow package.
# Build from the repository root (solve first):
#   docker build -f docker/mesh.Dockerfile --build-arg FOAM_IMAGE=roomflow/solve:latest -t roomflow/mesh:latest .
ARG FOAM_IMAGE=roomflow/solve:latest
FROM ${FOAM_IMAGE}

ENV ROOMFLOW_STAGE=mesh
RUN roomflow stages | grep -q "^mesh\b" && command -v snappyHexMesh

CMD ["worker", "mesh", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--heartbeat", "30", "--ack-wait", "600"]
