# Shared worker configuration (bus and store URLs) and the S3 credentials.
# The Secret holds DEVELOPMENT placeholders for the in-cluster MinIO: replace it (or point
# ROOMFLOW_STORE_URL at an external S3 bucket and put that bucket's key pair here) before production.
---
apiVersion: v1
kind: ConfigMap
metadata:
  name: roomflow-config
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: config
data:
  ROOMFLOW_NATS_URL: nats://nats.roomflow.svc.cluster.local:4222
  ROOMFLOW_STORE_URL: s3+http://minio.roomflow.svc.cluster.local:9000/roomflow
  ROOMFLOW_METRICS_PORT: '9100'
---
apiVersion: v1
kind: Secret
metadata:
  name: roomflow-s3
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: config
type: Opaque
stringData:
  ROOMFLOW_S3_ACCESS_KEY: roomflow
  ROOMFLOW_S3_SECRET_KEY: change-me-roomflow-secret
---
# NATS credentials (DEVELOPMENT placeholders: replace them). The NATS server reads them through
# nats-config (environment references), the workers through envFrom: never on a command line.
apiVersion: v1
kind: Secret
metadata:
  name: roomflow-nats-auth
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: config
type: Opaque
stringData:
  ROOMFLOW_NATS_USER: roomflow
  ROOMFLOW_NATS_PASSWORD: change-me-nats-password
