# roomflow lift worker: lifting per-view instance masks to 3-D votes on the cloud.
# Python dependencies: the core (docker/base.Dockerfile) plus the lift extra only (open3d).
# Build from the repository root:
#   docker build -f docker/lift.Dockerfile --build-arg BASE_IMAGE=roomflow/base:latest -t roomflow/lift:latest .
ARG BASE_IMAGE=roomflow/base:latest
FROM ${BASE_IMAGE}

USER root
# the stage's own extra, nothing else; fail the build unless the stage loads here
RUN pip install "/opt/roomflow[lift]" \
 && (roomflow stages | grep -q "^lift  (v" || (roomflow stages; exit 1))
USER roomflow

ENV ROOMFLOW_STAGE=lift
CMD ["worker", "lift", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]
