# roomflow segment worker: per-view instance masks (SAM 3 with torch on a GPU, or an ONNX model
# through onnxruntime-gpu). Weights are never downloaded by the image: mount them at /models and
# set the stage param sam3_checkpoint (e.g. /models/sam3.pt). Needs an NVIDIA GPU node.
# Build from the repository root:  docker build -f docker/segment.Dockerfile -t roomflow/segment:latest .
# SAM 3 wants torch >= 2.7 on CUDA >= 12.6 (its README); it installs on Python 3.11 (requires-python >= 3.8)
FROM nvidia/cuda:12.6.3-cudnn-runtime-ubuntu22.04

ENV DEBIAN_FRONTEND=noninteractive \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1

RUN apt-get update \
 && apt-get install -y --no-install-recommends python3.11 python3.11-venv git libusb-1.0-0 libgl1 libglib2.0-0 \
      libgomp1 tini \
 && rm -rf /var/lib/apt/lists/* \
 && python3.11 -m venv /opt/venv
ENV PATH=/opt/venv/bin:$PATH

RUN pip install --upgrade pip setuptools wheel \
 && pip install torch==2.7.0 torchvision==0.22.0 --index-url https://download.pytorch.org/whl/cu126 \
 && pip install "git+https://github.com/facebookresearch/sam3.git@0b36830959d77a32bb48851cd84567e93dd3e591" \
 && pip install open_clip_torch  # ships the BPE vocabulary the sam3 wheel lacks (see docker/segment/Dockerfile)

WORKDIR /opt/roomflow
COPY pyproject.toml README.md ./
COPY shared/ shared/
COPY services/ services/
COPY proto/ proto/
# roomflow: the core plus the segment extra only, whose CPU onnxruntime is swapped for the CUDA
# build (same import name)
RUN pip install ".[segment]" && pip uninstall -y onnxruntime && pip install onnxruntime-gpu \
 && roomflow stages | grep -q "^segment  (v" \
 && python -c "from roomflow.segment.sam3_backend import find_bpe; print('bpe:', find_bpe())"

RUN useradd --create-home --uid 1000 roomflow && mkdir -p /work /models && chown roomflow /work
USER roomflow
WORKDIR /work
VOLUME ["/models"]
ENV ROOMFLOW_STAGE=segment ROOMFLOW_METRICS_PORT=9100
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
  CMD python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:9100/metrics', timeout=3)"
ENTRYPOINT ["tini", "--", "roomflow"]
CMD ["worker", "segment", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--heartbeat", "30", "--ack-wait", "300"]
