# roomflow metrics worker: contaminant clearance metrics (t50/t80/t90/AUC) and plots (matplotlib).
# Python dependencies: the core (docker/base.Dockerfile) plus the metrics extra only (matplotlib).
# Build from the repository root:
#   docker build -f docker/metrics.Dockerfile --build-arg BASE_IMAGE=roomflow/base:latest -t roomflow/metrics:latest .
ARG BASE_IMAGE=roomflow/base:latest
FROM ${BASE_IMAGE}

USER root
# the stage's own extra, nothing else; fail the build unless the stage loads here
RUN pip install "/opt/roomflow[metrics]" \
 && (roomflow stages | grep -q "^metrics  (v" || (roomflow stages; exit 1))
USER roomflow

ENV ROOMFLOW_STAGE=metrics
CMD ["worker", "metrics", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]
