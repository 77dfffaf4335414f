apiVersion: apps/v1
kind: Deployment
metadata:
  name: mst-worker-cpu
spec:
  replicas: 1   # KEDA scales it on the global queue (autoscaling.yaml)
  selector:
    matchLabels: { app.kubernetes.io/name: mst-worker-cpu }
  template:
    metadata:
      labels: { app.kubernetes.io/name: mst-worker-cpu }
    spec:
      # SIGTERM: the worker stops its tasks and hands back its leases within this.
      terminationGracePeriodSeconds: 30
      securityContext: { runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001 }
      containers:
        - name: worker
          image: mstypography
          command: ["mst-worker"]
          args: ["--concurrency", "2"]
          env:
            - name: MST_SERVER
              value: http://mst-server:80
            - name: MST_KEY
              valueFrom: { secretKeyRef: { name: mst-secrets, key: worker-key } }
            - name: MST_KINDS
              value: global,local
            - name: MST_WORKER_NAME
              valueFrom: { fieldRef: { fieldPath: metadata.name } }
            - name: RUST_LOG
              value: info
          resources:
            requests: { cpu: "2", memory: 1Gi }
            limits: { memory: 3Gi }
