# Nothing reaches a pod unless allowed here. Workers (pods with label roomflow.io/stage) and the
# orchestrator reach only NATS, S3 and DNS; nothing reaches a worker except the metrics scraper
# (pods labelled roomflow.io/metrics-scraper=true in a namespace labelled the same).
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: default-deny
  namespace: roomflow
spec:
  podSelector: {}
  policyTypes:
  - Ingress
  - Egress
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: workers
  namespace: roomflow
spec:
  podSelector:
    matchExpressions:
    - key: roomflow.io/stage
      operator: Exists
  policyTypes:
  - Ingress
  - Egress
  ingress:
  - from:
    - namespaceSelector:
        matchLabels:
          roomflow.io/metrics-scraper: 'true'
      podSelector:
        matchLabels:
          roomflow.io/metrics-scraper: 'true'
    ports:
    - protocol: TCP
      port: 9100
  egress:
  - to:
    - podSelector:
        matchLabels:
          app.kubernetes.io/name: nats
    ports:
    - protocol: TCP
      port: 4222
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
    - protocol: TCP
      port: 53
---
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: orchestrator
  namespace: roomflow
spec:
  podSelector:
    matchLabels:
      roomflow.io/role: orchestrator
  policyTypes:
  - Ingress
  - Egress
  ingress:
  - from:
    - namespaceSelector:
        matchLabels:
          roomflow.io/metrics-scraper: 'true'
      podSelector:
        matchLabels:
          roomflow.io/metrics-scraper: 'true'
    ports:
    - protocol: TCP
      port: 9100
  egress:
  - to:
    - podSelector:
        matchLabels:
          app.kubernetes.io/name: nats
    ports:
    - protocol: TCP
      port: 4222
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
    - protocol: TCP
      port: 53
---
# NATS: clients (workers, orchestrator, pods labelled roomflow.io/nats-client=true: submitters)
# on 4222; the monitoring port 8222 for the scraper and KEDA (namespace keda).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: nats
  namespace: roomflow
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: nats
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
          roomflow.io/nats-client: 'true'
    ports:
    - protocol: TCP
      port: 4222
  - from:
    - namespaceSelector:
        matchLabels:
          roomflow.io/metrics-scraper: 'true'
    - namespaceSelector:
        matchLabels:
          kubernetes.io/metadata.name: keda
    ports:
    - protocol: TCP
      port: 8222
