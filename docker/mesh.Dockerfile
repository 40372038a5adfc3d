# roomflow mesh worker: blockMesh + snappyHexMesh + checkMesh on the scene's CFD surfaces (MPI).
# Python dependencies: the core only (the mesh stage has no extra); OpenFOAM from docker/foam.Dockerfile.
# Build from the repository root (foam first):
#   docker build -f docker/mesh.Dockerfile --build-arg FOAM_IMAGE=roomflow/foam:latest -t roomflow/mesh:latest .
ARG FOAM_IMAGE=roomflow/foam:latest
FROM ${FOAM_IMAGE}

ENV ROOMFLOW_STAGE=mesh
RUN roomflow stages | grep -q "^mesh  (v" && command -v snappyHexMesh

CMD ["worker", "mesh", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--heartbeat", "30", "--ack-wait", "600"]
