# NATS with JetStream: one replica StatefulSet with a persistent volume for the streams
# (ROOMFLOW_JOBS work queue, ROOMFLOW_RESULTS, ROOMFLOW_DEAD; the workers create them).
# Clients authenticate with the roomflow-nats-auth Secret (user + password, read from the
# environment by nats.conf below, so the password is in no command line).
---
apiVersion: v1
kind: ConfigMap
metadata:
  name: nats-config
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: bus
data:
  nats.conf: |
    authorization {
      user: $ROOMFLOW_NATS_USER
      password: $ROOMFLOW_NATS_PASSWORD
    }
---
apiVersion: v1
kind: Service
metadata:
  name: nats
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: bus
spec:
  selector:
    app.kubernetes.io/name: nats
  ports:
  - name: client
    port: 4222
    targetPort: client
  - name: monitor
    port: 8222
    targetPort: monitor
---
apiVersion: v1
kind: Service
metadata:
  name: nats-headless
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: bus
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: nats
  ports:
  - name: client
    port: 4222
    targetPort: client
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: nats
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: bus
spec:
  serviceName: nats-headless
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: nats
  template:
    metadata:
      labels:
        app.kubernetes.io/name: nats
        app.kubernetes.io/part-of: roomflow
    spec:
      terminationGracePeriodSeconds: 60
      containers:
      - name: nats
        image: nats:2.10-alpine
        args:
        - -c
        - /etc/nats/nats.conf
        - -js
        - -sd
        - /data/jetstream
        - -m
        - '8222'
        - --max_file_store
        - 20G
        envFrom:
        - secretRef:
            name: roomflow-nats-auth
        ports:
        - name: client
          containerPort: 4222
        - name: monitor
          containerPort: 8222
        resources:
          requests:
            cpu: 250m
            memory: 512Mi
          limits:
            memory: 2Gi
        livenessProbe:
          httpGet: &id001
            path: /healthz?js-enabled-only=true
            port: monitor
          initialDelaySeconds: 10
          periodSeconds: 30
        readinessProbe:
          httpGet: *id001
          periodSeconds: 10
        volumeMounts:
        - name: data
          mountPath: /data
        - name: config
          mountPath: /etc/nats
          readOnly: true
      volumes:
      - name: config
        configMap:
          name: nats-config
  volumeClaimTemplates:
  - metadata:
      name: data
    spec:
      accessModes:
      - ReadWriteOnce
      resources:
        requests:
          storage: 20Gi
