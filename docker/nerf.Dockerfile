# roomflow nerf worker: dense room cloud from the posed views (nerfstudio backend on a GPU;
# the stereo / oracle backends also run on CPU). Needs an NVIDIA GPU node (nvidia-container-toolkit).
# Build from the repository root:  docker build -f docker/nerf.Dockerfile -t roomflow/nerf:latest .
FROM nvidia/cuda:12.4.1-cudnn-devel-ubuntu22.04

ENV DEBIAN_FRONTEND=noninteractive \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    TCNN_CUDA_ARCHITECTURES="80;86;89;90" \
    TORCH_CUDA_ARCH_LIST="8.0;8.6;8.9;9.0"

# Python 3.11 for roomflow, Ubuntu's 3.10 for nerfstudio (as docker/nerfstudio/Dockerfile); build tools
# for tiny-cuda-nn; open3d/OpenCV runtime libraries
RUN apt-get update \
 && apt-get install -y --no-install-recommends python3.11 python3.11-venv python3.10 python3.10-venv \
      python3.10-dev build-essential git \
      ninja-build libusb-1.0-0 libgl1 libglib2.0-0 libgomp1 ffmpeg tini \
 && rm -rf /var/lib/apt/lists/*

# nerfstudio pins old opencv/protobuf, so it gets its own venv; the stage calls its CLIs
# (ns-train, ns-export) as subprocesses, found on PATH. CUDA 12.4 torch first, so nerfstudio
# does not pull a CPU build.
RUN python3.10 -m venv /opt/nerfstudio \
 && /opt/nerfstudio/bin/pip install --upgrade pip setuptools wheel \
 && /opt/nerfstudio/bin/pip install torch==2.4.1 torchvision==0.19.1 --index-url https://download.pytorch.org/whl/cu124 \
 && /opt/nerfstudio/bin/pip install nerfstudio==1.1.5 \
 && PATH=/opt/nerfstudio/bin:$PATH /opt/nerfstudio/bin/pip install --no-build-isolation \
      "git+https://github.com/NVlabs/tiny-cuda-nn/#subdirectory=bindings/torch" \
 && mkdir -p /opt/ns-bin && ln -s /opt/nerfstudio/bin/ns-* /opt/ns-bin/ \
 && /opt/ns-bin/ns-export pointcloud --help > /dev/null

# roomflow in its own venv; only the ns-* entry points of the nerfstudio venv are on PATH
RUN python3.11 -m venv /opt/venv
ENV PATH=/opt/venv/bin:/opt/ns-bin:$PATH

WORKDIR /opt/roomflow
COPY pyproject.toml README.md ./
COPY shared/ shared/
COPY services/ services/
COPY proto/ proto/
# roomflow: the core plus the nerf extra only (open3d)
RUN pip install --upgrade pip setuptools wheel && pip install ".[nerf]" \
 && roomflow stages | grep -q "^nerf  (v" && command -v ns-train && command -v ns-export

RUN useradd --create-home --uid 1000 roomflow && mkdir -p /work && chown roomflow /work
USER roomflow
WORKDIR /work
ENV ROOMFLOW_STAGE=nerf ROOMFLOW_METRICS_PORT=9100
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
  CMD python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:9100/metrics', timeout=3)"
ENTRYPOINT ["tini", "--", "roomflow"]
CMD ["worker", "nerf", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--heartbeat", "30", "--ack-wait", "300"]
