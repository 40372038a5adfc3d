"""deploy/k8s/: each kustomize overlay renders (kubectl kustomize) and validates offline, and fits the bus layout.

Overlays: ``dev`` (one node, MinIO, no GPU) and ``campus`` (cpu/gpu/mpi pools, KEDA, solve as a
ScaledJob). Every rendered Kubernetes object validates strictly against the Kubernetes schemas
kubernetes-validate ships; KEDA objects (CRDs, no offline schema) are checked by hand below.
"""

from __future__ import annotations

import re

import pytest
import yaml

from roomflow.core.bus.subjects import JOBS_STREAM, consumer_name
from roomflow.core.stages import stage_entry_points
from roomflow.testing.k8s import render, worker_pods

KUBERNETES_VERSION = "1.33.0"  # kubernetes-validate ships offline schemas for it
BUILTIN = {"samplecloud", "voxeldown", "cloudstats"}
WORKER_SHUTDOWN_GRACE_S = 20  # roomflow.core.bus.worker.WorkerConfig.shutdown_grace_s
OVERLAYS = ["dev", "campus"]
STAGE_MODULES = {name: point.module for name, point in stage_entry_points().items()}


def is_keda(doc: dict) -> bool:
    return doc["apiVersion"].startswith("keda.sh/")


def by_name(docs, kind: str) -> dict[str, dict]:
    return {doc["metadata"]["name"]: doc for doc in docs if doc["kind"] == kind}


@pytest.mark.parametrize("overlay", OVERLAYS)
def test_every_object_validates_strictly_offline(overlay):
    import kubernetes_validate
    from kubernetes_validate.utils import all_versions

    docs = render(overlay)
    assert KUBERNETES_VERSION.rsplit(".", 1)[0] in {v.rsplit(".", 1)[0] for v in all_versions()}
    assert len(docs) >= 30
    for doc in docs:
        if doc["kind"] != "Namespace":
            assert doc["metadata"]["namespace"] == "roomflow", doc["metadata"]["name"]
        if is_keda(doc):
            continue
        try:
            kubernetes_validate.validate(doc, KUBERNETES_VERSION, strict=True)
        except kubernetes_validate.ValidationError as error:
            pytest.fail(f"{overlay}: {doc['kind']}/{doc['metadata']['name']}: {error.message}")


def test_a_broken_manifest_is_rejected():
    """The validator really checks: a Deployment with a misspelt field fails."""
    import kubernetes_validate

    broken = {"apiVersion": "apps/v1", "kind": "Deployment", "metadata": {"name": "x"},
              "spec": {"replicas": "one", "selector": {"matchLabels": {"a": "b"}},
                       "template": {"metadata": {"labels": {"a": "b"}}, "spec": {"containers": [{"name": "c"}]}}}}
    with pytest.raises(kubernetes_validate.ValidationError):
        kubernetes_validate.validate(broken, KUBERNETES_VERSION, strict=True)


@pytest.mark.parametrize("overlay", OVERLAYS)
def test_one_worker_per_registered_stage_and_an_orchestrator(overlay):
    docs = render(overlay)
    pods = worker_pods(docs)
    for name, pod in pods.items():
        args = pod["containers"][0]["args"]
        assert args[0] == "worker" and args[1] in STAGE_MODULES and name == f"{args[1]}-worker", name
    missing = {stage for stage in STAGE_MODULES if stage not in BUILTIN} - {name.removesuffix("-worker") for name in pods}
    assert not missing, f"stages without a worker: {sorted(missing)}"
    orchestrator = by_name(docs, "Deployment")["orchestrator"]
    assert orchestrator["spec"]["template"]["spec"]["containers"][0]["args"][0] == "orchestrator"
    assert orchestrator["spec"]["replicas"] == (1 if overlay == "dev" else 2)


def test_campus_pools_resources_and_probes():
    docs = render("campus")
    for name, pod in worker_pods(docs).items():
        container = pod["containers"][0]
        stage = container["args"][1]
        pool = pod["nodeSelector"]["roomflow.io/pool"]
        limits, requests = container["resources"]["limits"], container["resources"]["requests"]
        assert "cpu" in requests and "memory" in requests, name
        if stage in {"nerf", "segment"}:
            assert pool == "gpu" and limits["nvidia.com/gpu"] == 1, name
            assert any(t["key"] == "nvidia.com/gpu" for t in pod["tolerations"]), name
        else:
            assert "nvidia.com/gpu" not in limits, name
        if stage == "solve":
            assert pool == "mpi" and int(requests["cpu"]) >= 16
            assert any(m["mountPath"] == "/dev/shm" for m in container["volumeMounts"])
        args = container["args"]
        assert float(args[args.index("--heartbeat") + 1]) < float(args[args.index("--ack-wait") + 1]), name
        assert pod["terminationGracePeriodSeconds"] > WORKER_SHUTDOWN_GRACE_S, name
        if "livenessProbe" in container:
            probe = " ".join(container["livenessProbe"]["exec"]["command"])
            assert "127.0.0.1" in probe and "ROOMFLOW_METRICS_PORT" in probe and "/metrics" in probe, name
        else:
            assert name == "solve-worker"  # a ScaledJob pod serves one job and exits


def test_dev_needs_one_node_without_gpus():
    docs = render("dev")
    for name, pod in worker_pods(docs).items():
        resources = pod["containers"][0]["resources"]
        assert "nodeSelector" not in pod and "tolerations" not in pod, name
        assert not any("nvidia.com/gpu" in part for part in resources.values()), name
        assert int(str(resources["requests"]["cpu"]).rstrip("m")) <= 8, name
    assert "minio" in by_name(docs, "Deployment") and "minio" in by_name(docs, "Service")
    assert not [doc for doc in docs if is_keda(doc)]


@pytest.mark.parametrize("overlay", OVERLAYS)
def test_references_resolve(overlay):
    docs = render(overlay)
    kinds: dict[str, set[str]] = {}
    for doc in docs:
        kinds.setdefault(doc["kind"], set()).add(doc["metadata"]["name"])
    config = by_name(docs, "ConfigMap")["roomflow-config"]
    secret = by_name(docs, "Secret")["roomflow-s3"]
    assert {"ROOMFLOW_S3_ACCESS_KEY", "ROOMFLOW_S3_SECRET_KEY"} <= set(secret["stringData"])
    pods = {**worker_pods(docs), "orchestrator": by_name(docs, "Deployment")["orchestrator"]["spec"]["template"]["spec"]}
    for name, pod in pods.items():
        container = pod["containers"][0]
        for source in container["envFrom"]:
            kind, ref = ("ConfigMap", source["configMapRef"]) if "configMapRef" in source else ("Secret", source["secretRef"])
            assert ref["name"] in kinds[kind], f"{name}: {kind} {ref['name']}"
        assert "roomflow-nats-auth" in {s.get("secretRef", {}).get("name") for s in container["envFrom"]}, name
        for variable in re.findall(r"\$\((\w+)\)", " ".join(container["args"])):
            assert variable in config["data"], f"{name}: $({variable}) is not in roomflow-config"
        for volume in pod.get("volumes", []):
            if "persistentVolumeClaim" in volume:
                assert volume["persistentVolumeClaim"]["claimName"] in kinds["PersistentVolumeClaim"]
    nats = by_name(docs, "StatefulSet")["nats"]
    nats_pod = nats["spec"]["template"]["spec"]
    assert "-js" in nats_pod["containers"][0]["args"] or "jetstream" in by_name(docs, "ConfigMap")[
        "nats-config"]["data"]["nats.conf"]
    assert "nats" in kinds["Service"]


@pytest.mark.parametrize("overlay", OVERLAYS)
def test_network_policies_fence_the_workers(overlay):
    docs = render(overlay)
    policies = by_name(docs, "NetworkPolicy")
    deny = policies["default-deny"]["spec"]
    assert deny["podSelector"] == {} and set(deny["policyTypes"]) == {"Ingress", "Egress"}
    workers = policies["workers"]["spec"]
    assert workers["podSelector"]["matchExpressions"][0]["key"] == "roomflow.io/stage"
    (ingress,) = workers["ingress"]  # only the metrics scraper reaches a worker, on the metrics port
    config = by_name(docs, "ConfigMap")["roomflow-config"]["data"]
    assert [p["port"] for p in ingress["ports"]] == [int(config["ROOMFLOW_METRICS_PORT"])]
    assert all(peer["podSelector"]["matchLabels"] == {"roomflow.io/metrics-scraper": "true"} for peer in ingress["from"])
    egress_ports = sorted(port["port"] for rule in workers["egress"] for port in rule["ports"])
    assert set(egress_ports) == {4222, 9000, 53}  # NATS, S3, DNS: nothing else
    for pod_labels in [doc["spec"]["template"]["metadata"]["labels"] for doc in docs if doc["kind"] == "Deployment"
                       and doc["metadata"]["name"].endswith("-worker")]:
        assert "roomflow.io/stage" in pod_labels  # every worker pod is under the policy


@pytest.mark.parametrize("overlay", OVERLAYS)
def test_disruption_budgets_cover_orchestrator_nats_and_workers(overlay):
    docs = render(overlay)
    budgets = by_name(docs, "PodDisruptionBudget")
    assert set(budgets) >= {"orchestrator", "nats", "workers"}
    assert all(budget["spec"]["maxUnavailable"] == 1 for budget in budgets.values())
    labels = [doc["spec"]["template"]["metadata"]["labels"] for doc in docs if doc["kind"] in {"Deployment", "StatefulSet"}]
    for name in ("orchestrator", "nats"):
        wanted = budgets[name]["spec"]["selector"]["matchLabels"]
        assert any(wanted.items() <= pod.items() for pod in labels), name


def test_campus_keda_scales_each_stage_consumer_and_solve_is_a_scaled_job():
    docs = render("campus")
    deployments = {name for name in by_name(docs, "Deployment") if name.endswith("-worker")}
    scalers = by_name(docs, "ScaledObject")
    assert {doc["spec"]["scaleTargetRef"]["name"] for doc in scalers.values()} == deployments
    assert "solve-worker" not in deployments
    jobs = by_name(docs, "ScaledJob")
    for doc in [*scalers.values(), *jobs.values()]:
        stage = doc["metadata"]["name"].removesuffix("-worker")
        trigger = doc["spec"]["triggers"][0]
        assert trigger["type"] == "nats-jetstream"
        assert trigger["metadata"]["stream"] == JOBS_STREAM and trigger["metadata"]["consumer"] == consumer_name(stage)
    solve = jobs["solve-worker"]["spec"]["jobTargetRef"]["template"]["spec"]
    container = solve["containers"][0]
    args = container["args"]
    assert args[args.index("--max-jobs") + 1] == "1" and solve["restartPolicy"] == "Never"
    run = yaml.safe_load(by_name(docs, "ConfigMap")["roomflow-run-config"]["data"]["run.yaml"])
    assert run["params"]["solve"]["ranks"] == int(container["resources"]["requests"]["cpu"])  # a rank per core
    from roomflow.core.runs.config import RunConfig

    RunConfig.model_validate(run)
