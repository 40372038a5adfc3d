# MinIO: reached by the workers, the orchestrator and the bucket-making Job only.
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: minio
  namespace: roomflow
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: minio
  policyTypes:
  - Ingress
  ingress:
  - from:
    - podSelector:
        matchExpressions:
        - key: roomflow.io/stage
          operator: Exists
    - podSelector:
        matchLabels:
          roomflow.io/role: orchestrator
    - podSelector:
        matchLabels:
          app.kubernetes.io/name: minio-make-bucket
    ports:
    - protocol: TCP
      port: 9000
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: minio-make-bucket
  namespace: roomflow
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: minio-make-bucket
  policyTypes:
  - Egress
  egress:
  - to:
    - podSelector:
        matchLabels:
          app.kubernetes.io/name: minio
    ports:
    - protocol: TCP
      port: 9000
  - to:
    - namespaceSelector: {}
      podSelector:
        matchLabels:
          k8s-app: kube-dns
    ports:
    - protocol: UDP
      port: 53
