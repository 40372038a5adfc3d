#!/bin/sh
# The base image of every roomflow image, made without a registry: debootstrap --variant=minbase
# bookworm from the Debian mirror apt already uses here (read from the apt sources at run time),
# plus Python 3.11 and CA certificates, then `docker import` as roomflow/bookworm:minbase.
# The root file system is built under ROOMFLOW_DOCKER_CACHE (default /var/tmp/roomflow-docker),
# never inside the repository. Skipped when the image exists already (FORCE=1 rebuilds).
set -eu
IMAGE="${BASE_IMAGE:-roomflow/bookworm:minbase}"
CACHE="${ROOMFLOW_DOCKER_CACHE:-/var/tmp/roomflow-docker}"
DOCKER="${DOCKER:-docker}"
if [ -z "${FORCE:-}" ] && "$DOCKER" image inspect "$IMAGE" >/dev/null 2>&1; then
  echo "$IMAGE exists (FORCE=1 rebuilds it)"; exit 0
fi
# the first archive URI ending in /debian (not -security, not a third-party repository)
mirror=$(grep -rhoE 'https?://[^ ]+/debian/?( |$)' /etc/apt/sources.list /etc/apt/sources.list.d/ 2>/dev/null \
         | tr -d ' ' | head -n 1)
[ -n "$mirror" ] || { echo "no Debian mirror in the apt sources" >&2; exit 2; }
rootfs="$CACHE/rootfs-bookworm"
rm -rf "$rootfs" && mkdir -p "$rootfs"
debootstrap --variant=minbase --include=python3,python3-venv,python3-pip,ca-certificates,tini \
  bookworm "$rootfs" "$mirror"
rm -rf "$rootfs/var/cache/apt/archives/"*.deb "$rootfs/var/lib/apt/lists/"*
tar -C "$rootfs" -c . | "$DOCKER" import - "$IMAGE"
echo "imported $IMAGE from $mirror"
