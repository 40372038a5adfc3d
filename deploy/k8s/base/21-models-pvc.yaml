# Read-only model checkpoints for the segment worker (e.g. sam3.pt), copied in by an operator:
# weights are never downloaded by the images. Set the segment param sam3_checkpoint=/models/sam3.pt.
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: roomflow-models
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: models
spec:
  accessModes:
  - ReadOnlyMany
  resources:
    requests:
      storage: 20Gi
