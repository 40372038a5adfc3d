# Voluntary disruptions (node drains) take at most one pod of a kind at a time; a drained
# worker's job is nak'ed or redelivered, a drained orchestrator's replica carries on.
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: orchestrator
  namespace: roomflow
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: orchestrator
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: nats
  namespace: roomflow
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: nats
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: workers
  namespace: roomflow
spec:
  maxUnavailable: 1
  selector:
    matchExpressions:
    - key: roomflow.io/stage
      operator: Exists
