# solve as a KEDA ScaledJob: one Kubernetes Job per waiting solve job on the stage-solve
# consumer; its pod serves exactly one job (`--max-jobs 1`) with OpenFOAM under mpirun on the
# many-core mpi pool, one rank per requested core (solve.ranks in run-config.yaml = cpu below).
---
apiVersion: keda.sh/v1alpha1
kind: ScaledJob
metadata:
  name: solve-worker
  namespace: roomflow
  labels:
    app.kubernetes.io/part-of: roomflow
    app.kubernetes.io/component: worker
    roomflow.io/stage: solve
spec:
  pollingInterval: 10
  maxReplicaCount: 16
  successfulJobsHistoryLimit: 5
  failedJobsHistoryLimit: 5
  scalingStrategy:
    strategy: accurate
  jobTargetRef:
    parallelism: 1
    completions: 1
    backoffLimit: 2
    activeDeadlineSeconds: 86400
    template:
      metadata:
        labels:
          app.kubernetes.io/name: solve-worker
          app.kubernetes.io/part-of: roomflow
          roomflow.io/stage: solve
      spec:
        restartPolicy: Never
        terminationGracePeriodSeconds: 300
        nodeSelector:
          roomflow.io/pool: mpi
        tolerations:
        - key: roomflow.io/pool
          operator: Equal
          value: mpi
          effect: NoSchedule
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
          - --max-jobs
          - '1'
          - --work-dir
          - /work
          envFrom:
          - configMapRef:
              name: roomflow-config
          - secretRef:
              name: roomflow-s3
          - secretRef:
              name: roomflow-nats-auth
          env:
          - name: OMP_NUM_THREADS
            value: '1'
          resources:
            requests:
              cpu: '32'
              memory: 64Gi
            limits:
              cpu: '32'
              memory: 128Gi
          volumeMounts:
          - name: scratch
            mountPath: /work
          - name: dshm
            mountPath: /dev/shm
          securityContext:
            allowPrivilegeEscalation: false
            runAsNonRoot: true
            runAsUser: 1000
        volumes:
        - name: scratch
          emptyDir: {}
        - name: dshm
          emptyDir:
            medium: Memory
            sizeLimit: 8Gi
  triggers:
  - type: nats-jetstream
    metadata:
      natsServerMonitoringEndpoint: nats.roomflow.svc.cluster.local:8222
      account: $G
      stream: ROOMFLOW_JOBS
      consumer: stage-solve
      lagThreshold: '1'
