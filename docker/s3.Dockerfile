# S3 server: nanio (PyPI), the credential-checking S3-compatible server the tests use (no MinIO
# image without a registry). A bucket is a folder: the entrypoint creates $S3_BUCKET.
ARG BASE_IMAGE=roomflow/bookworm:minbase
FROM ${BASE_IMAGE}
RUN --mount=type=secret,id=pipcert python3 -m venv /opt/nanio \
 && PIP_CERT=/run/secrets/pipcert /opt/nanio/bin/pip install --disable-pip-version-check "nanio>=0.1.7" \
 && mkdir -p /data
COPY docker/entrypoints/s3.sh /usr/local/bin/roomflow-s3
EXPOSE 9000
ENTRYPOINT ["tini", "--", "/usr/local/bin/roomflow-s3"]
