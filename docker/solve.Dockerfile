# roomflow solve worker: OpenFOAM ventilation runs (buoyant solvers, passive scalar) with MPI on many cores.
# Python dependencies: the core (docker/foam.Dockerfile) plus the solve extra only (matplotlib).
# Build from the repository root (foam first):
#   docker build -f docker/solve.Dockerfile --build-arg FOAM_IMAGE=roomflow/foam:latest -t roomflow/solve:latest .
ARG FOAM_IMAGE=roomflow/foam:latest
FROM ${FOAM_IMAGE}

USER root
# the stage's own extra, nothing else; fail the build unless the stage loads here
RUN pip install "/opt/roomflow[solve]" \
 && (roomflow stages | grep -q "^solve  (v" || (roomflow stages; exit 1))
USER roomflow

ENV ROOMFLOW_STAGE=solve
# OpenFOAM runs take hours: heartbeat every 30 s, redelivery only after 10 minutes of silence
CMD ["worker", "solve", "--nats", "nats://nats:4222", "--store", "s3+http://minio:9000/roomflow", "--metrics-port", "9100", "--heartbeat", "30", "--ack-wait", "600", "--max-deliver", "3"]
