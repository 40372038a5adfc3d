# roomflow orchestrator: `roomflow orchestrator --nats URL --store URL` (run state in JetStream KV).
ARG RUNTIME_IMAGE=roomflow/runtime:latest
FROM ${RUNTIME_IMAGE}
CMD ["orchestrator", "--nats", "nats://nats:4222", "--store", "s3+http://s3:9000/roomflow", "--metrics-port", "9100", "--metrics-host", "0.0.0.0"]
