# MSTypography on Kubernetes: `kubectl apply -k deploy/k8s` (after filling secret.yaml).
# Server replicas behind a Service, a CPU worker pool, a GPU worker pool on nodes with
# NVIDIA GPUs, both pools scaled by KEDA on the PostgreSQL queue.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: mstypography
labels:
  - pairs:
      app.kubernetes.io/part-of: mstypography
    includeSelectors: false
resources:
  - namespace.yaml
  - secret.yaml
  - server.yaml
  - worker-cpu.yaml
  - worker-gpu.yaml
  - autoscaling.yaml
images:
  - name: mstypography
    newTag: latest
  - name: mstypography-gpu
    newTag: latest
