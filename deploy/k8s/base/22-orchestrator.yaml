# The orchestrator (`roomflow orchestrator`): two replicas sharing the submission and result
# consumers; every run-state change is compare-and-set on JetStream KV (bucket roomflow_runs),
# so either replica may die at any moment. Metrics (runs in flight, queue depth per stage, stage
# latency) on :9100 for the scraper only (see 40-network-policies.yaml).
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: orchestrator
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: orchestrator
spec:
  replicas: 2
  revisionHistoryLimit: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: orchestrator
  template:
    metadata:
      labels:
        app.kubernetes.io/name: orchestrator
        app.kubernetes.io/part-of: roomflow
        roomflow.io/role: orchestrator
    spec:
      terminationGracePeriodSeconds: 30
      nodeSelector:
        roomflow.io/pool: cpu
      containers:
      - name: orchestrator
        image: roomflow/orchestrator:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - orchestrator
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        ports:
        - name: metrics
          containerPort: 9100
        resources:
          requests:
            cpu: 250m
            memory: 256Mi
          limits:
            memory: 1Gi
        livenessProbe:
          httpGet:
            path: /metrics
            port: metrics
          initialDelaySeconds: 20
          periodSeconds: 20
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
