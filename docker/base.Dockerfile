# roomflow base image: Python 3.11 and the roomflow core only (`pip install .`, no extra): pydantic,
# numpy, scipy, pyyaml, tqdm, nats-py, minio, prometheus-client, OpenCV (headless), trimesh,
# manifold3d, rtree, networkx, packaging. It serves the stages without an extra (ingest, evaluate,
# the builtins); the CPU stage images (sfm, lift, instance, fit, metrics, synth) build FROM it and
# add their own extra only. The sources stay in /opt/roomflow for them.
# Build from the repository root:  docker build -f docker/base.Dockerfile -t roomflow/base:latest .
FROM python:3.11-slim-bookworm

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

# libusb/libgl/libgomp: runtime libraries of OpenCV and of the stage images' open3d; ffmpeg: video decoding (ingest)
RUN apt-get update \
 && apt-get install -y --no-install-recommends libusb-1.0-0 libgl1 libglib2.0-0 libgomp1 ffmpeg tini \
 && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/roomflow
COPY pyproject.toml README.md ./
COPY shared/ shared/
COPY services/ services/
COPY proto/ proto/
RUN pip install . && roomflow stages > /dev/null

# the worker runs as an unprivileged user; scratch space for job work dirs
RUN useradd --create-home --uid 1000 roomflow && mkdir -p /work && chown roomflow /work
USER roomflow
WORKDIR /work
ENV ROOMFLOW_METRICS_PORT=9100

# liveness: the worker's Prometheus endpoint on 127.0.0.1 answers
HEALTHCHECK --interval=30s --timeout=5s --start-period=30s --retries=3 \
  CMD python -c "import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ.get('ROOMFLOW_METRICS_PORT', '9100'), timeout=3)"

# tini forwards SIGTERM so the worker finishes or naks its job and drains
ENTRYPOINT ["tini", "--", "roomflow"]
CMD ["stages"]
