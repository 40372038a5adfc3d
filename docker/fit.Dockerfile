# roomflow fit worker: template / procedural object fitting (open3d registration).
# CPU only: builds FROM the base image (docker/base.Dockerfile), which has every dependency.
# Build from the repository root:
#   docker build -f docker/fit.Dockerfile --build-arg BASE_IMAGE=roomflow/base:latest -t roomflow/fit:latest .
ARG BASE_IMAGE=roomflow/base:latest
FROM ${BASE_IMAGE}

ENV ROOMFLOW_STAGE=fit
# fail the build if the stage does not register in this image
RUN roomflow stages | grep -q "^fit\b" || (roomflow stages; exit 1)

CMD ["worker", "fit", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]
