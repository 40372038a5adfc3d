# roomflow OpenFOAM base: Debian bookworm's OpenFOAM v1912 (`openfoam`, with openmpi) and Python 3.11
# as python3 (the stack the project is tested on), with the roomflow core only (`pip install .`, no
# extra; the same Python packages as docker/base.Dockerfile). The mesh image (no extra) and the solve
# image (the solve extra) build FROM it.
# Build from the repository root:  docker build -f docker/foam.Dockerfile -t roomflow/foam:latest .
FROM debian:bookworm-slim

ENV DEBIAN_FRONTEND=noninteractive \
    PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    WM_PROJECT_DIR=/usr/share/openfoam \
    OMPI_MCA_btl_vader_single_copy_mechanism=none

RUN apt-get update \
 && apt-get install -y --no-install-recommends openfoam openmpi-bin libopenmpi-dev python3 python3-venv \
      libusb-1.0-0 libgl1 libglib2.0-0 libgomp1 tini procps \
 && rm -rf /var/lib/apt/lists/* \
 && python3 -m venv /opt/venv
# Debian installs the OpenFOAM binaries in /usr/bin
ENV PATH=/opt/venv/bin:$PATH

WORKDIR /opt/roomflow
COPY pyproject.toml README.md ./
COPY shared/ shared/
COPY services/ services/
COPY proto/ proto/
RUN pip install --upgrade pip setuptools wheel && pip install . \
 && roomflow stages > /dev/null && command -v simpleFoam && command -v mpirun

RUN useradd --create-home --uid 1000 roomflow && mkdir -p /work && chown roomflow /work
USER roomflow
WORKDIR /work
ENV ROOMFLOW_METRICS_PORT=9100
HEALTHCHECK --interval=60s --timeout=5s --start-period=30s --retries=3 \
  CMD python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:9100/metrics', timeout=3)"
ENTRYPOINT ["tini", "--", "roomflow"]
CMD ["stages"]
