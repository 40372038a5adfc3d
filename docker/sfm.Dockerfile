# roomflow sfm worker: structure from motion on the 360 frames (pycolmap rig SfM, levelling, scale).
# CPU only: builds FROM the base image (docker/base.Dockerfile), which has every dependency.
# Build from the repository root:
#   docker build -f docker/sfm.Dockerfile --build-arg BASE_IMAGE=roomflow/base:latest -t roomflow/sfm:latest .
ARG BASE_IMAGE=roomflow/base:latest
FROM ${BASE_IMAGE}

ENV ROOMFLOW_STAGE=sfm
# fail the build if the stage does not register in this image
RUN roomflow stages | grep -q "^sfm\b" || (roomflow stages; exit 1)

CMD ["worker", "sfm", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]
