# roomflow sfm worker: structure from motion on the 360 frames (pycolmap rig SfM, levelling, scale).
# Python dependencies: the core (docker/base.Dockerfile) plus the sfm extra only (pycolmap, open3d).
# Build from the repository root:
#   docker build -f docker/sfm.Dockerfile --build-arg BASE_IMAGE=roomflow/base:latest -t roomflow/sfm:latest .
ARG BASE_IMAGE=roomflow/base:latest
FROM ${BASE_IMAGE}

USER root
# the stage's own extra, nothing else; fail the build unless the stage loads here
RUN pip install "/opt/roomflow[sfm]" \
 && (roomflow stages | grep -q "^sfm  (v" || (roomflow stages; exit 1))
USER roomflow

ENV ROOMFLOW_STAGE=sfm
CMD ["worker", "sfm", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]
