# roomflow on one machine: NATS (JetStream), MinIO (S3) and one worker per stage.
#
# Build the images first, in order (base -> CPU stages; foam -> mesh, solve): docker/build-images.sh
# Each stage image holds the core plus its own stage's extra only (docker/*.Dockerfile).
#   docker compose -f docker/docker-compose.yml --profile pipeline up -d    # every stage worker
#   docker compose -f docker/docker-compose.yml --profile stubbed up -d     # builtin test stages only
# then submit from the host with roomflow.core.bus.client.BusExecutor(
# "nats://127.0.0.1:4222") with store s3+http://127.0.0.1:9000/roomflow.
# The nerf and segment workers need the NVIDIA container toolkit (GPU reservations below);
# mount model checkpoints into ./models (segment reads them at /models).
# Workers: `roomflow worker STAGE`; metrics on 127.0.0.1:9100 inside each container (healthcheck).

name: roomflow

x-worker: &worker
  restart: unless-stopped
  stop_grace_period: 60s          # SIGTERM: the worker finishes or naks its job, then drains
  depends_on:
    nats:
      condition: service_healthy
    minio-init:
      condition: service_completed_successfully
  environment: &worker-env
    ROOMFLOW_S3_ACCESS_KEY: ${MINIO_ROOT_USER:-roomflow}
    ROOMFLOW_S3_SECRET_KEY: ${MINIO_ROOT_PASSWORD:-roomflow-secret-key}
  volumes:
    - scratch:/work

x-gpu: &gpu
  deploy:
    resources:
      reservations:
        devices:
          - driver: nvidia
            count: 1
            capabilities: [gpu]

services:
  nats:
    image: nats:2.10-alpine
    command: ["-js", "-sd", "/data", "-m", "8222"]
    ports: ["127.0.0.1:4222:4222", "127.0.0.1:8222:8222"]
    volumes: ["nats-data:/data"]
    healthcheck:
      test: ["CMD", "wget", "-q", "-O", "/dev/null", "http://127.0.0.1:8222/healthz?js-enabled-only=true"]
      interval: 5s
      timeout: 3s
      retries: 20

  minio:
    image: minio/minio:RELEASE.2024-10-13T13-34-11Z
    command: ["server", "/data", "--console-address", ":9001"]
    environment:
      MINIO_ROOT_USER: ${MINIO_ROOT_USER:-roomflow}
      MINIO_ROOT_PASSWORD: ${MINIO_ROOT_PASSWORD:-roomflow-secret-key}
    ports: ["127.0.0.1:9000:9000", "127.0.0.1:9001:9001"]
    volumes: ["minio-data:/data"]
    healthcheck:
      test: ["CMD", "mc", "ready", "local"]
      interval: 5s
      timeout: 3s
      retries: 20

  minio-init:                      # creates the artifact bucket once
    image: minio/mc:RELEASE.2024-10-08T09-37-26Z
    depends_on:
      minio:
        condition: service_healthy
    environment:
      MINIO_ROOT_USER: ${MINIO_ROOT_USER:-roomflow}
      MINIO_ROOT_PASSWORD: ${MINIO_ROOT_PASSWORD:-roomflow-secret-key}
    entrypoint: ["/bin/sh", "-c"]
    command: ["mc alias set local http://minio:9000 \"$$MINIO_ROOT_USER\" \"$$MINIO_ROOT_PASSWORD\" && mc mb --ignore-existing local/roomflow"]

  # --- one worker per pipeline stage (profile: pipeline) ---------------------------------
  ingest-worker:
    <<: [*worker]
    image: roomflow/base:latest
    build:
      context: ..
      dockerfile: docker/base.Dockerfile
    profiles: ["pipeline"]
    command: ["worker", "ingest", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]

  sfm-worker:
    <<: [*worker]
    image: roomflow/sfm:latest
    build:
      context: ..
      dockerfile: docker/sfm.Dockerfile
      args:
        BASE_IMAGE: roomflow/base:latest
    profiles: ["pipeline"]
    command: ["worker", "sfm", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]

  nerf-worker:
    <<: [*worker, *gpu]
    image: roomflow/nerf:latest
    build:
      context: ..
      dockerfile: docker/nerf.Dockerfile
    profiles: ["pipeline"]
    command: ["worker", "nerf", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--heartbeat", "30", "--ack-wait", "300"]

  segment-worker:
    <<: [*worker, *gpu]
    image: roomflow/segment:latest
    build:
      context: ..
      dockerfile: docker/segment.Dockerfile
    profiles: ["pipeline"]
    command: ["worker", "segment", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--heartbeat", "30", "--ack-wait", "300"]
    volumes:
      - scratch:/work
      - ./models:/models:ro

  lift-worker:
    <<: [*worker]
    image: roomflow/lift:latest
    build:
      context: ..
      dockerfile: docker/lift.Dockerfile
      args:
        BASE_IMAGE: roomflow/base:latest
    profiles: ["pipeline"]
    command: ["worker", "lift", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]

  instance-worker:
    <<: [*worker]
    image: roomflow/instance:latest
    build:
      context: ..
      dockerfile: docker/instance.Dockerfile
      args:
        BASE_IMAGE: roomflow/base:latest
    profiles: ["pipeline"]
    command: ["worker", "instance", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]

  fit-worker:
    <<: [*worker]
    image: roomflow/fit:latest
    build:
      context: ..
      dockerfile: docker/fit.Dockerfile
      args:
        BASE_IMAGE: roomflow/base:latest
    profiles: ["pipeline"]
    command: ["worker", "fit", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]

  mesh-worker:
    <<: [*worker]
    image: roomflow/mesh:latest
    build:
      context: ..
      dockerfile: docker/mesh.Dockerfile
      args:
        FOAM_IMAGE: roomflow/foam:latest
    profiles: ["pipeline"]
    command: ["worker", "mesh", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--heartbeat", "30", "--ack-wait", "600"]
    shm_size: 2gb                 # MPI shared-memory transport

  solve-worker:
    <<: [*worker]
    image: roomflow/solve:latest
    build:
      context: ..
      dockerfile: docker/solve.Dockerfile
      args:
        FOAM_IMAGE: roomflow/foam:latest
    profiles: ["pipeline"]
    command: ["worker", "solve", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--heartbeat", "30", "--ack-wait", "600", "--max-deliver", "3"]
    shm_size: 2gb                 # MPI shared-memory transport

  metrics-worker:
    <<: [*worker]
    image: roomflow/metrics:latest
    build:
      context: ..
      dockerfile: docker/metrics.Dockerfile
      args:
        BASE_IMAGE: roomflow/base:latest
    profiles: ["pipeline"]
    command: ["worker", "metrics", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]

  synth-worker:                 # synthetic captures with known truth (renders on CPU)
    <<: *worker
    image: roomflow/synth:latest
    build:
      context: ..
      dockerfile: docker/synth.Dockerfile
      args:
        BASE_IMAGE: roomflow/base:latest
    profiles: ["pipeline"]
    command: ["worker", "synth", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]

  evaluate-worker:                 # scores a run against a synthetic capture's truth
    <<: *worker
    image: roomflow/base:latest
    build:
      context: ..
      dockerfile: docker/base.Dockerfile
    profiles: ["pipeline"]
    command: ["worker", "evaluate", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100"]

  # --- stubbed services (profile: stubbed): workers of the small builtin stages ------------
  samplecloud-worker:
    <<: *worker
    image: roomflow/base:latest
    build:
      context: ..
      dockerfile: docker/base.Dockerfile
    profiles: ["stubbed"]
    command: ["worker", "samplecloud", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--ack-wait", "10", "--heartbeat", "2"]

  voxeldown-worker:
    <<: *worker
    image: roomflow/base:latest
    build:
      context: ..
      dockerfile: docker/base.Dockerfile
    profiles: ["stubbed"]
    deploy:
      replicas: 2
    command: ["worker", "voxeldown", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--ack-wait", "10", "--heartbeat", "2"]

  cloudstats-worker:
    <<: *worker
    image: roomflow/base:latest
    build:
      context: ..
      dockerfile: docker/base.Dockerfile
    profiles: ["stubbed"]
    command: ["worker", "cloudstats", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--ack-wait", "10", "--heartbeat", "2"]

volumes:
  nats-data:
  minio-data:
  scratch:
