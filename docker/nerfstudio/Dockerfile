# nerfstudio only: the ns-train / ns-export CLIs the roomflow nerf stage (backend nerfstudio) calls as
# subprocesses (roomflow.nerf.nerfstudio_backend). nerfstudio pins old opencv/protobuf, so it never
# shares a venv with roomflow: use this image as a base or sidecar and put /opt/nerfstudio/bin on PATH
# (docker/nerf.Dockerfile does the same inside the nerf worker image).
# Build from the repository root:  docker build -f docker/nerfstudio/Dockerfile -t roomflow/nerfstudio:latest .
# Smoke test on a GPU node:        docker run --gpus all roomflow/nerfstudio:latest ns-train nerfacto --help
FROM nvidia/cuda:12.4.1-cudnn-devel-ubuntu22.04

ENV DEBIAN_FRONTEND=noninteractive \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    TCNN_CUDA_ARCHITECTURES="80;86;89;90" \
    TORCH_CUDA_ARCH_LIST="8.0;8.6;8.9;9.0"

RUN apt-get update \
 && apt-get install -y --no-install-recommends python3.10 python3.10-venv python3.10-dev build-essential git \
      ninja-build libgl1 libglib2.0-0 libgomp1 ffmpeg \
 && rm -rf /var/lib/apt/lists/*

# CUDA torch first so nerfstudio does not pull a CPU build; tiny-cuda-nn for nerfacto's hash grids
RUN python3.10 -m venv /opt/nerfstudio \
 && /opt/nerfstudio/bin/pip install --upgrade pip setuptools wheel \
 && /opt/nerfstudio/bin/pip install torch==2.4.1 torchvision==0.19.1 --index-url https://download.pytorch.org/whl/cu124 \
 && /opt/nerfstudio/bin/pip install nerfstudio==1.1.5 \
 && PATH=/opt/nerfstudio/bin:$PATH /opt/nerfstudio/bin/pip install --no-build-isolation \
      "git+https://github.com/NVlabs/tiny-cuda-nn/#subdirectory=bindings/torch"

ENV PATH=/opt/nerfstudio/bin:$PATH
RUN command -v ns-train && command -v ns-export && ns-export pointcloud --help > /dev/null
WORKDIR /work
