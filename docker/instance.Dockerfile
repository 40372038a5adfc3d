# roomflow instance worker: 3-D instance clustering of the lifted votes.
# Python dependencies: the core only (docker/base.Dockerfile); the instance stage has no extra.
# Build from the repository root:
#   docker build -f docker/instance.Dockerfile --build-arg BASE_IMAGE=roomflow/base:latest -t roomflow/instance:latest .
ARG BASE_IMAGE=roomflow/base:latest
FROM ${BASE_IMAGE}

ENV ROOMFLOW_STAGE=instance
# fail the build unless the stage loads in this image
RUN roomflow stages | grep -q "^instance  (v" || (roomflow stages; exit 1)

CMD ["worker", "instance", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]
