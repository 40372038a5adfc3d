# campus: node pools cpu / gpu / mpi (label roomflow.io/pool; gpu and mpi nodes tainted), KEDA
# scaling every worker on its JetStream backlog, solve as a KEDA ScaledJob (one pod per solve
# job, mpirun inside on one rank per requested core), an external S3 bucket, two orchestrators.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: roomflow
resources:
- ../../base
- keda-scaledobjects.yaml
- solve-scaledjob.yaml
- run-config.yaml
- external-s3-network-policy.yaml
patches:
- target:
    kind: Deployment
    name: solve-worker
  patch: |-
    $patch: delete
    apiVersion: apps/v1
    kind: Deployment
    metadata:
      name: solve-worker
- target:
    kind: ConfigMap
    name: roomflow-config
  patch: |-
    - op: replace
      path: /data/ROOMFLOW_STORE_URL
      value: s3+https://s3.campus.example/roomflow
