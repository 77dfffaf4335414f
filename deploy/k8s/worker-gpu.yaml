apiVersion: apps/v1
kind: Deployment
metadata:
  name: mst-worker-gpu
spec:
  replicas: 1   # KEDA scales it on the local queue (autoscaling.yaml)
  selector:
    matchLabels: { app.kubernetes.io/name: mst-worker-gpu }
  template:
    metadata:
      labels: { app.kubernetes.io/name: mst-worker-gpu }
    spec:
      terminationGracePeriodSeconds: 30
      securityContext: { runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001 }
      nodeSelector:
        nvidia.com/gpu.present: "true"
      tolerations:
        - { key: nvidia.com/gpu, operator: Exists, effect: NoSchedule }
      containers:
        - name: worker
          image: mstypography-gpu
          command: ["mst-worker"]
          args: ["--concurrency", "1", "--gpu"]
          env:
            - name: MST_SERVER
              value: http://mst-server:80
            - name: MST_KEY
              valueFrom: { secretKeyRef: { name: mst-secrets, key: worker-key } }
            - name: MST_KINDS
              value: local,global
            - name: MST_WORKER_NAME
              valueFrom: { fieldRef: { fieldPath: metadata.name } }
            - name: NVIDIA_DRIVER_CAPABILITIES
              value: compute,utility,graphics
            - name: RUST_LOG
              value: info
          resources:
            limits: { nvidia.com/gpu: 1, memory: 8Gi }
            requests: { cpu: "2", memory: 2Gi }
