# roomflow base: namespace, config and secrets, NATS (JetStream, auth from a Secret), one worker
# Deployment per stage, the orchestrator, NetworkPolicies and PodDisruptionBudgets.
# Overlays: overlays/dev (one node, MinIO, no GPU), overlays/campus (cpu/gpu/mpi pools, KEDA).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: roomflow
resources:
- 00-namespace.yaml
- 01-config.yaml
- 10-nats.yaml
- 20-workers.yaml
- 21-models-pvc.yaml
- 22-orchestrator.yaml
- 40-network-policies.yaml
- 41-disruption-budgets.yaml
