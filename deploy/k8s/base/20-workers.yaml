# One Deployment per stage worker (`roomflow worker STAGE`), all reading the bus/store URLs from
# roomflow-config and the S3 key pair from roomflow-s3. Node pools by label roomflow.io/pool:
#   cpu: general nodes; gpu: NVIDIA nodes (nvidia.com/gpu resource, device plugin installed);
#   mpi: many-core nodes for OpenFOAM (mesh, solve), tainted roomflow.io/pool=mpi:NoSchedule.
# Liveness: the worker's Prometheus endpoint on 127.0.0.1:$ROOMFLOW_METRICS_PORT answers (exec probe,
# since the endpoint binds to loopback only). SIGTERM: the worker finishes or naks its job, then drains.
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: ingest-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: ingest
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: ingest-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: ingest-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: ingest
    spec:
      terminationGracePeriodSeconds: 60
      nodeSelector:
        roomflow.io/pool: cpu
      containers:
      - name: worker
        image: roomflow/base:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - ingest
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '10'
        - --ack-wait
        - '60'
        - --max-deliver
        - '5'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '1'
            memory: 2Gi
          limits:
            memory: 4Gi
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
      volumes:
      - name: scratch
        emptyDir: {}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: sfm-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: sfm
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: sfm-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: sfm-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: sfm
    spec:
      terminationGracePeriodSeconds: 60
      nodeSelector:
        roomflow.io/pool: cpu
      containers:
      - name: worker
        image: roomflow/sfm:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - sfm
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '10'
        - --ack-wait
        - '120'
        - --max-deliver
        - '5'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '8'
            memory: 16Gi
          limits:
            memory: 32Gi
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
      volumes:
      - name: scratch
        emptyDir: {}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: nerf-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: nerf
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: nerf-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: nerf-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: nerf
    spec:
      terminationGracePeriodSeconds: 120
      nodeSelector:
        roomflow.io/pool: gpu
      containers:
      - name: worker
        image: roomflow/nerf:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - nerf
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '30'
        - --ack-wait
        - '300'
        - --max-deliver
        - '3'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '4'
            memory: 24Gi
            nvidia.com/gpu: 1
          limits:
            memory: 48Gi
            nvidia.com/gpu: 1
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
      volumes:
      - name: scratch
        emptyDir: {}
      tolerations:
      - key: nvidia.com/gpu
        operator: Exists
        effect: NoSchedule
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: segment-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: segment
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: segment-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: segment-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: segment
    spec:
      terminationGracePeriodSeconds: 120
      nodeSelector:
        roomflow.io/pool: gpu
      containers:
      - name: worker
        image: roomflow/segment:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - segment
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '30'
        - --ack-wait
        - '300'
        - --max-deliver
        - '3'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '4'
            memory: 16Gi
            nvidia.com/gpu: 1
          limits:
            memory: 32Gi
            nvidia.com/gpu: 1
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        - name: models
          mountPath: /models
          readOnly: true
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
      volumes:
      - name: scratch
        emptyDir: {}
      - name: models
        persistentVolumeClaim:
          claimName: roomflow-models
          readOnly: true
      tolerations:
      - key: nvidia.com/gpu
        operator: Exists
        effect: NoSchedule
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: lift-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: lift
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: lift-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: lift-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: lift
    spec:
      terminationGracePeriodSeconds: 60
      nodeSelector:
        roomflow.io/pool: cpu
      containers:
      - name: worker
        image: roomflow/lift:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - lift
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '10'
        - --ack-wait
        - '120'
        - --max-deliver
        - '5'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '4'
            memory: 8Gi
          limits:
            memory: 16Gi
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
      volumes:
      - name: scratch
        emptyDir: {}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: instance-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: instance
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: instance-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: instance-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: instance
    spec:
      terminationGracePeriodSeconds: 60
      nodeSelector:
        roomflow.io/pool: cpu
      containers:
      - name: worker
        image: roomflow/instance:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - instance
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '10'
        - --ack-wait
        - '120'
        - --max-deliver
        - '5'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '2'
            memory: 8Gi
          limits:
            memory: 16Gi
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
      volumes:
      - name: scratch
        emptyDir: {}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: fit-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: fit
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: fit-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: fit-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: fit
    spec:
      terminationGracePeriodSeconds: 60
      nodeSelector:
        roomflow.io/pool: cpu
      containers:
      - name: worker
        image: roomflow/fit:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - fit
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '10'
        - --ack-wait
        - '120'
        - --max-deliver
        - '5'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '4'
            memory: 8Gi
          limits:
            memory: 16Gi
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
      volumes:
      - name: scratch
        emptyDir: {}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mesh-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: mesh
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: mesh-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: mesh-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: mesh
    spec:
      terminationGracePeriodSeconds: 120
      nodeSelector:
        roomflow.io/pool: mpi
      containers:
      - name: worker
        image: roomflow/mesh:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - mesh
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '30'
        - --ack-wait
        - '600'
        - --max-deliver
        - '3'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '8'
            memory: 16Gi
          limits:
            memory: 32Gi
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        - name: dshm
          mountPath: /dev/shm
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
        env:
        - name: OMP_NUM_THREADS
          value: '1'
      volumes:
      - name: scratch
        emptyDir: {}
      - name: dshm
        emptyDir:
          medium: Memory
          sizeLimit: 8Gi
      tolerations:
      - key: roomflow.io/pool
        operator: Equal
        value: mpi
        effect: NoSchedule
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: solve-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: solve
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: solve-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: solve-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: solve
    spec:
      terminationGracePeriodSeconds: 300
      nodeSelector:
        roomflow.io/pool: mpi
      containers:
      - name: worker
        image: roomflow/solve:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - solve
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '30'
        - --ack-wait
        - '600'
        - --max-deliver
        - '3'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '32'
            memory: 64Gi
          limits:
            memory: 128Gi
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        - name: dshm
          mountPath: /dev/shm
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
        env:
        - name: OMP_NUM_THREADS
          value: '1'
      volumes:
      - name: scratch
        emptyDir: {}
      - name: dshm
        emptyDir:
          medium: Memory
          sizeLimit: 8Gi
      tolerations:
      - key: roomflow.io/pool
        operator: Equal
        value: mpi
        effect: NoSchedule
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: metrics-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: metrics
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: metrics-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: metrics-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: metrics
    spec:
      terminationGracePeriodSeconds: 60
      nodeSelector:
        roomflow.io/pool: cpu
      containers:
      - name: worker
        image: roomflow/metrics:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - metrics
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '10'
        - --ack-wait
        - '60'
        - --max-deliver
        - '5'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '1'
            memory: 2Gi
          limits:
            memory: 4Gi
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
      volumes:
      - name: scratch
        emptyDir: {}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: synth-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: synth
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: synth-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: synth-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: synth
    spec:
      terminationGracePeriodSeconds: 60
      nodeSelector:
        roomflow.io/pool: cpu
      containers:
      - name: worker
        image: roomflow/synth:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - synth
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '10'
        - --ack-wait
        - '120'
        - --max-deliver
        - '5'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '2'
            memory: 4Gi
          limits:
            memory: 8Gi
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
      volumes:
      - name: scratch
        emptyDir: {}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: evaluate-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: evaluate
spec:
  replicas: 1
  revisionHistoryLimit: 3
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: evaluate-worker
  template:
    metadata:
      labels:
        app.kubernetes.io/name: evaluate-worker
        app.kubernetes.io/part-of: roomflow
        roomflow.io/stage: evaluate
    spec:
      terminationGracePeriodSeconds: 60
      nodeSelector:
        roomflow.io/pool: cpu
      containers:
      - name: worker
        image: roomflow/base:0.1.0
        imagePullPolicy: IfNotPresent
        args:
        - worker
        - evaluate
        - --nats
        - $(ROOMFLOW_NATS_URL)
        - --store
        - $(ROOMFLOW_STORE_URL)
        - --metrics-port
        - $(ROOMFLOW_METRICS_PORT)
        - --metrics-host
        - 0.0.0.0
        - --heartbeat
        - '10'
        - --ack-wait
        - '60'
        - --max-deliver
        - '5'
        - --work-dir
        - /work
        envFrom:
        - configMapRef:
            name: roomflow-config
        - secretRef:
            name: roomflow-s3
        - secretRef:
            name: roomflow-nats-auth
        resources:
          requests:
            cpu: '1'
            memory: 4Gi
          limits:
            memory: 8Gi
        livenessProbe:
          exec:
            command:
            - python
            - -c
            - import os,urllib.request; urllib.request.urlopen('http://127.0.0.1:%s/metrics' % os.environ['ROOMFLOW_METRICS_PORT'],
              timeout=3)
          initialDelaySeconds: 30
          periodSeconds: 30
          timeoutSeconds: 5
          failureThreshold: 3
        volumeMounts:
        - name: scratch
          mountPath: /work
        securityContext:
          allowPrivilegeEscalation: false
          runAsNonRoot: true
          runAsUser: 1000
      volumes:
      - name: scratch
        emptyDir: {}
