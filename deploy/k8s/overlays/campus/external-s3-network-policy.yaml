# Campus S3 is outside the cluster: workers and orchestrators may reach it on 443 at its
# address range only (REPLACE 192.0.2.0/24, a documentation range, with the bucket endpoint's).
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: external-s3
  namespace: roomflow
spec:
  podSelector:
    matchExpressions:
    - key: app.kubernetes.io/name
      operator: In
      values: [orchestrator, ingest-worker, sfm-worker, nerf-worker, segment-worker, lift-worker, instance-worker,
               fit-worker, mesh-worker, solve-worker, metrics-worker, synth-worker, evaluate-worker]
  policyTypes:
  - Egress
  egress:
  - to:
    - ipBlock:
        cidr: 192.0.2.0/24
    ports:
    - protocol: TCP
      port: 443
