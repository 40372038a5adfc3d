# roomflow metrics worker: contaminant clearance metrics (t50/t80/t90/AUC) and plots (matplotlib).
# CPU only: builds FROM the base image (docker/base.Dockerfile), which has every dependency.
# Build from the repository root:
#   docker build -f docker/metrics.Dockerfile --build-arg BASE_IMAGE=roomflow/base:latest -t roomflow/metrics:latest .
ARG BASE_IMAGE=roomflow/base:latest
FROM ${BASE_IMAGE}

ENV ROOMFLOW_STAGE=metrics
# fail the build if the stage does not register in this image
RUN roomflow stages | grep -q "^metrics\b" || (roomflow stages; exit 1)

CMD ["worker", "metrics", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]
