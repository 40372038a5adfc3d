# roomflow solve worker: OpenFOAM ventilation runs (snappyHexMesh, buoyant solvers, passive
# scalar) with MPI on many cores. Debian bookworm ships OpenFOAM v1912 (`openfoam`, with openmpi)
# and Python 3.11 as python3, the same stack the project is tested on.
# Build from the repository root:  docker build -f docker/solve.Dockerfile -t roomflow/solve:latest .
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
 && roomflow stages | grep -q "^solve\b" \
 && command -v simpleFoam && command -v mpirun

RUN useradd --create-home --uid 1000 roomflow && mkdir -p /work && chown roomflow /work
USER roomflow
WORKDIR /work
ENV ROOMFLOW_STAGE=solve ROOMFLOW_METRICS_PORT=9100
HEALTHCHECK --interval=60s --timeout=5s --start-period=30s --retries=3 \
  CMD python -c "import urllib.request; urllib.request.urlopen('http://127.0.0.1:9100/metrics', timeout=3)"
ENTRYPOINT ["tini", "--", "roomflow"]
# OpenFOAM runs take hours: heartbeat every 30 s, redelivery only after 10 minutes of silence
CMD ["worker", "solve", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--heartbeat", "30", "--ack-wait", "600", "--max-deliver", "3"]
