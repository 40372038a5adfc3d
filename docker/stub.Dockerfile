# Stubbed workers (compose profile `stubbed`): the stand-in mesh/solve of roomflow.testing.stubs and
# the real metrics without pictures (roomflow.testing.quick_metrics), served by one worker pool.
ARG RUNTIME_IMAGE=roomflow/runtime:latest
FROM ${RUNTIME_IMAGE}
ENTRYPOINT ["tini", "--", "python", "-m", "roomflow.core.bus.pool"]
CMD ["mesh,solve,metrics", "--nats", "nats://nats:4222", "--store", "s3+http://s3:9000/roomflow", \
     "--preload", "roomflow.testing.stubs", "--preload", "roomflow.testing.quick_metrics"]
