# dev: one node, no GPU, MinIO in the cluster. Every worker runs one replica on whatever node
# there is (no pool selectors or taints); nerf and segment ask for no GPU (run them with the
# oracle / CPU backends); mesh and solve ask for 2 cores instead of the mpi pool's many.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: roomflow
resources:
- ../../base
- minio.yaml
- minio-network-policy.yaml
patches:
- target:
    kind: Deployment
    labelSelector: app.kubernetes.io/component in (worker,orchestrator)
  patch: |-
    - op: remove
      path: /spec/template/spec/nodeSelector
    - op: replace
      path: /spec/replicas
      value: 1
- target:
    kind: Deployment
    name: (nerf|segment)-worker
  patch: |-
    - op: remove
      path: /spec/template/spec/tolerations
    - op: remove
      path: /spec/template/spec/containers/0/resources/limits/nvidia.com~1gpu
    - op: remove
      path: /spec/template/spec/containers/0/resources/requests/nvidia.com~1gpu
- target:
    kind: Deployment
    name: (mesh|solve)-worker
  patch: |-
    - op: remove
      path: /spec/template/spec/tolerations
    - op: replace
      path: /spec/template/spec/containers/0/resources/requests/cpu
      value: '2'
    - op: replace
      path: /spec/template/spec/containers/0/resources/requests/memory
      value: 4Gi
