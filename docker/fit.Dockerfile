# roomflow fit worker: template / procedural object fitting (open3d registration).
# Python dependencies: the core (docker/base.Dockerfile) plus the fit extra only (open3d).
# Build from the repository root:
#   docker build -f docker/fit.Dockerfile --build-arg BASE_IMAGE=roomflow/base:latest -t roomflow/fit:latest .
ARG BASE_IMAGE=roomflow/base:latest
FROM ${BASE_IMAGE}

USER root
# the stage's own extra, nothing else; fail the build unless the stage loads here
RUN pip install "/opt/roomflow[fit]" \
 && (roomflow stages | grep -q "^fit  (v" || (roomflow stages; exit 1))
USER roomflow

ENV ROOMFLOW_STAGE=fit
CMD ["worker", "fit", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]
