# roomflow lift worker: lifting per-view instance masks to 3-D votes on the cloud.
# CPU only: builds FROM the base image (docker/base.Dockerfile), which has every dependency.
# Build from the repository root:
#   docker build -f docker/lift.Dockerfile --build-arg BASE_IMAGE=roomflow/base:latest -t roomflow/lift:latest .
ARG BASE_IMAGE=roomflow/base:latest
FROM ${BASE_IMAGE}

ENV ROOMFLOW_STAGE=lift
# fail the build if the stage does not register in this image
RUN roomflow stages | grep -q "^lift\b" || (roomflow stages; exit 1)

CMD ["worker", "lift", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]
