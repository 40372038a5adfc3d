# roomflow runtime on the registry-free base (docker/bootstrap-base.sh: debootstrap minbase bookworm
# + Python 3.11): a venv with the roomflow core only (`pip install .`, no extra). The light images
# (orchestrator, stubbed workers) build FROM it. pip reaches PyPI through `docker build --network
# host`; the host's CA bundle comes in as the build secret `pipcert` (never stored in a layer):
#   DOCKER_BUILDKIT=1 docker build --network host --secret id=pipcert,src=$PIP_CERT \
#     -f docker/runtime.Dockerfile -t roomflow/runtime:latest .
ARG BASE_IMAGE=roomflow/bookworm:minbase
FROM ${BASE_IMAGE}
ENV PYTHONDONTWRITEBYTECODE=1 PYTHONUNBUFFERED=1 PIP_DISABLE_PIP_VERSION_CHECK=1 PATH=/opt/venv/bin:$PATH
RUN python3 -m venv /opt/venv && useradd --create-home --uid 1000 roomflow && mkdir -p /work && chown roomflow /work
WORKDIR /opt/roomflow
# dependencies first, from pyproject.toml alone (cached while only the sources change): the core
# and the metrics extra (matplotlib: the stand-in workers run the real metrics code)
COPY pyproject.toml README.md ./
RUN --mount=type=secret,id=pipcert --mount=type=cache,target=/root/.cache/pip \
    PIP_CERT=/run/secrets/pipcert pip install "setuptools>=68" wheel \
 && PIP_CERT=/run/secrets/pipcert pip install --no-build-isolation ".[metrics]" && pip uninstall -y roomflow
COPY shared/ shared/
COPY services/ services/
COPY proto/ proto/
RUN pip install --no-deps --no-build-isolation . && roomflow stages > /dev/null
USER roomflow
WORKDIR /work
ENV ROOMFLOW_METRICS_PORT=9100
ENTRYPOINT ["tini", "--", "roomflow"]
CMD ["stages"]
