# KEDA ScaledObjects scaling each worker Deployment on its JetStream consumer backlog (stream
# ROOMFLOW_JOBS, consumer stage-<stage>); GPU/MPI workers scale to zero when idle. solve is a
# ScaledJob instead (solve-scaledjob.yaml): one pod per job, mpirun inside it.
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: ingest-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: ingest-worker
  minReplicaCount: 1
  maxReplicaCount: 8
  cooldownPeriod: 600
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-ingest
      lagThreshold: '1'
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: sfm-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: sfm-worker
  minReplicaCount: 1
  maxReplicaCount: 8
  cooldownPeriod: 600
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-sfm
      lagThreshold: '1'
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: nerf-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: nerf-worker
  minReplicaCount: 0
  maxReplicaCount: 2
  cooldownPeriod: 600
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-nerf
      lagThreshold: '1'
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: segment-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: segment-worker
  minReplicaCount: 0
  maxReplicaCount: 2
  cooldownPeriod: 600
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-segment
      lagThreshold: '1'
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: lift-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: lift-worker
  minReplicaCount: 1
  maxReplicaCount: 8
  cooldownPeriod: 600
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-lift
      lagThreshold: '1'
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: instance-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: instance-worker
  minReplicaCount: 1
  maxReplicaCount: 8
  cooldownPeriod: 600
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-instance
      lagThreshold: '1'
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: fit-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: fit-worker
  minReplicaCount: 1
  maxReplicaCount: 8
  cooldownPeriod: 600
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-fit
      lagThreshold: '1'
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: mesh-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: mesh-worker
  minReplicaCount: 0
  maxReplicaCount: 2
  cooldownPeriod: 600
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-mesh
      lagThreshold: '1'
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: metrics-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: metrics-worker
  minReplicaCount: 1
  maxReplicaCount: 8
  cooldownPeriod: 600
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-metrics
      lagThreshold: '1'
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: synth-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: synth-worker
  minReplicaCount: 1
  maxReplicaCount: 8
  cooldownPeriod: 600
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-synth
      lagThreshold: '1'
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: evaluate-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    name: evaluate-worker
  minReplicaCount: 1
  maxReplicaCount: 8
  cooldownPeriod: 600
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-evaluate
      lagThreshold: '1'
