#!/bin/sh
# nanio on 0.0.0.0:9000 with the bucket folder made (credentials: NANIO_ACCESS_KEY / NANIO_SECRET_KEY)
set -eu
mkdir -p "/data/${S3_BUCKET:-roomflow}"
exec /opt/nanio/bin/nanio serve --host 0.0.0.0 --port 9000 --data-dir /data --no-access-log --log-level warning
