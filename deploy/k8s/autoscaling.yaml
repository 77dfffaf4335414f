# KEDA scales the worker pools on the queue in PostgreSQL: one CPU worker per 8 queued
# global tasks, one GPU worker per 2 queued local tasks. (The same depths are the
# mst_queue_depth gauge of /metrics, for a Prometheus trigger instead.)
apiVersion: keda.sh/v1alpha1
kind: TriggerAuthentication
metadata:
  name: mst-postgres
spec:
  secretTargetRef:
    - { parameter: connection, name: mst-secrets, key: database-url }
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: mst-worker-cpu
spec:
  scaleTargetRef: { name: mst-worker-cpu }
  minReplicaCount: 1
  maxReplicaCount: 32
  triggers:
    - type: postgresql
      authenticationRef: { name: mst-postgres }
      metadata:
        query: "SELECT COUNT(*) FROM tasks WHERE state = 'queued' AND kind = 'global'"
        targetQueryValue: "8"
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: mst-worker-gpu
spec:
  scaleTargetRef: { name: mst-worker-gpu }
  minReplicaCount: 0
  maxReplicaCount: 8
  triggers:
    - type: postgresql
      authenticationRef: { name: mst-postgres }
      metadata:
        query: "SELECT COUNT(*) FROM tasks WHERE state = 'queued' AND kind = 'local'"
        targetQueryValue: "2"
