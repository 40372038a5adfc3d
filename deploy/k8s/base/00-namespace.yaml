# The roomflow namespace: everything below lives in it.
---
apiVersion: v1
kind: Namespace
metadata:
  name: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
