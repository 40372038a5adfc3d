# roomflow synth worker: synthetic 360 captures with ground truth (Open3D ray casting, ffmpeg video).
# Python dependencies: the core (docker/base.Dockerfile) plus the synth extra only (open3d, imageio-ffmpeg).
# Build from the repository root:
#   docker build -f docker/synth.Dockerfile --build-arg BASE_IMAGE=roomflow/base:latest -t roomflow/synth:latest .
ARG BASE_IMAGE=roomflow/base:latest
FROM ${BASE_IMAGE}

USER root
# the stage's own extra, nothing else; fail the build unless the stage loads here
RUN pip install "/opt/roomflow[synth]" \
 && (roomflow stages | grep -q "^synth  (v" || (roomflow stages; exit 1))
USER roomflow

ENV ROOMFLOW_STAGE=synth
CMD ["worker", "synth", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]
