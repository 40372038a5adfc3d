"""deploy/k8s/: every manifest validates offline against Kubernetes schemas and fits the bus layout."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from roomflow.core.bus.subjects import JOBS_STREAM, consumer_name
from roomflow.core.stages import stage_entry_points

K8S = Path(__file__).resolve().parents[2] / "deploy" / "k8s"
ROOT = K8S.parents[1]
KUBERNETES_VERSION = "1.33.0"  # kubernetes-validate ships offline schemas for it
BUILTIN = {"samplecloud", "voxeldown", "cloudstats"}
WORKER_SHUTDOWN_GRACE_S = 20  # roomflow.core.bus.worker.WorkerConfig.shutdown_grace_s


def _documents(folder: Path) -> list[tuple[str, dict]]:
    found = []
    for path in sorted(folder.glob("*.yaml")):
        found += [(path.name, doc) for doc in yaml.safe_load_all(path.read_text()) if doc]
    return found


@pytest.fixture(scope="module")
def manifests() -> list[tuple[str, dict]]:
    return _documents(K8S)


def _workers(manifests) -> dict[str, dict]:
    return {doc["metadata"]["name"]: doc for _, doc in manifests
            if doc["kind"] == "Deployment" and doc["metadata"]["name"].endswith("-worker")}


STAGE_MODULES = {name: point.module for name, point in stage_entry_points().items()}


def _stage_exists(stage: str) -> bool:
    return stage in STAGE_MODULES


def test_every_manifest_validates_strictly_offline(manifests):
    import kubernetes_validate

    from kubernetes_validate.utils import all_versions

    assert KUBERNETES_VERSION.rsplit(".", 1)[0] in {v.rsplit(".", 1)[0] for v in all_versions()}
    assert len(manifests) >= 10
    for filename, doc in manifests:
        try:
            kubernetes_validate.validate(doc, KUBERNETES_VERSION, strict=True)
        except kubernetes_validate.ValidationError as error:
            pytest.fail(f"{filename} {doc['kind']}/{doc['metadata']['name']}: {error.message}")
        if doc["kind"] != "Namespace":
            assert doc["metadata"]["namespace"] == "roomflow", f"{filename}: {doc['metadata']['name']}"


def test_a_broken_manifest_is_rejected():
    """The validator really checks: a Deployment with a misspelt field fails."""
    import kubernetes_validate

    broken = {"apiVersion": "apps/v1", "kind": "Deployment", "metadata": {"name": "x"},
              "spec": {"replicas": "one", "selector": {"matchLabels": {"a": "b"}},
                       "template": {"metadata": {"labels": {"a": "b"}}, "spec": {"containers": [{"name": "c"}]}}}}
    with pytest.raises(kubernetes_validate.ValidationError):
        kubernetes_validate.validate(broken, KUBERNETES_VERSION, strict=True)


def test_one_worker_deployment_per_registered_stage(manifests):
    workers = _workers(manifests)
    for name, doc in workers.items():
        args = doc["spec"]["template"]["spec"]["containers"][0]["args"]
        assert args[0] == "worker" and args[1] in STAGE_MODULES, name
        assert name == f"{args[1]}-worker"
    served = {doc["spec"]["template"]["spec"]["containers"][0]["args"][1] for doc in workers.values()}
    missing = {stage for stage in STAGE_MODULES if stage not in BUILTIN and _stage_exists(stage)} - served
    assert not missing, f"stages without a worker Deployment: {sorted(missing)}"


def test_node_pools_resources_and_probes(manifests):
    for name, doc in _workers(manifests).items():
        pod = doc["spec"]["template"]["spec"]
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
        probe = " ".join(container["livenessProbe"]["exec"]["command"])
        assert "127.0.0.1" in probe and "ROOMFLOW_METRICS_PORT" in probe and "/metrics" in probe, name
        args = container["args"]
        assert float(args[args.index("--heartbeat") + 1]) < float(args[args.index("--ack-wait") + 1]), name
        assert pod["terminationGracePeriodSeconds"] > WORKER_SHUTDOWN_GRACE_S, name


def test_references_resolve(manifests):
    by_kind: dict[str, set[str]] = {}
    for _, doc in manifests:
        by_kind.setdefault(doc["kind"], set()).add(doc["metadata"]["name"])
    config = next(doc for _, doc in manifests
                  if doc["kind"] == "ConfigMap" and doc["metadata"]["name"] == "roomflow-config")
    secret = next(doc for _, doc in manifests if doc["kind"] == "Secret")
    assert {"ROOMFLOW_S3_ACCESS_KEY", "ROOMFLOW_S3_SECRET_KEY"} <= set(secret["stringData"])
    for name, doc in _workers(manifests).items():
        container = doc["spec"]["template"]["spec"]["containers"][0]
        for source in container["envFrom"]:
            if "configMapRef" in source:
                kind, ref = "ConfigMap", source["configMapRef"]
            else:
                kind, ref = "Secret", source["secretRef"]
            assert ref["name"] in by_kind[kind], f"{name}: {kind} {ref['name']}"
        for variable in re.findall(r"\$\((\w+)\)", " ".join(container["args"])):
            assert variable in config["data"], f"{name}: $({variable}) is not in roomflow-config"
        for volume in doc["spec"]["template"]["spec"]["volumes"]:
            if "persistentVolumeClaim" in volume:
                assert volume["persistentVolumeClaim"]["claimName"] in by_kind["PersistentVolumeClaim"]
    for _, doc in manifests:
        if doc["kind"] == "HorizontalPodAutoscaler":
            assert doc["spec"]["scaleTargetRef"]["name"] in by_kind["Deployment"]
    nats = next(doc for _, doc in manifests if doc["kind"] == "StatefulSet" and doc["metadata"]["name"] == "nats")
    assert "-js" in nats["spec"]["template"]["spec"]["containers"][0]["args"]
    assert "nats" in by_kind["Service"] and "minio" in by_kind["Service"]


def test_keda_scalers_watch_each_stage_consumer(manifests):
    workers = _workers(manifests)
    scalers = [doc for _, doc in _documents(K8S / "keda") if doc["kind"] == "ScaledObject"]
    assert {doc["spec"]["scaleTargetRef"]["name"] for doc in scalers} == set(workers)
    for doc in scalers:
        stage = doc["spec"]["scaleTargetRef"]["name"].removesuffix("-worker")
        trigger = doc["spec"]["triggers"][0]["metadata"]
        assert trigger["stream"] == JOBS_STREAM and trigger["consumer"] == consumer_name(stage)
