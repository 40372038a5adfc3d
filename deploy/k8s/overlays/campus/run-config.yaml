# The run config campus submissions use (`roomflow fleet submit` with `config: run.yaml`, or
# `roomflow submit --config`): solve.ranks equals the solve ScaledJob pod's CPU request, so
# mpirun starts one rank per requested core.
---
apiVersion: v1
kind: ConfigMap
metadata:
  name: roomflow-run-config
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: config
data:
  run.yaml: |
    backends: {sfm: colmap, nerf: stereo, segment: sam3}
    mesh_preset: default
    params:
      solve: {ranks: 32}
