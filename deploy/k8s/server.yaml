apiVersion: apps/v1
kind: Deployment
metadata:
  name: mst-server
spec:
  replicas: 2
  selector:
    matchLabels: { app.kubernetes.io/name: mst-server }
  strategy:
    rollingUpdate: { maxUnavailable: 0, maxSurge: 1 }
  template:
    metadata:
      labels: { app.kubernetes.io/name: mst-server }
    spec:
      # SIGTERM drains: no new leases, streams end; embedded workers hand back leases.
      terminationGracePeriodSeconds: 30
      securityContext: { runAsNonRoot: true, runAsUser: 10001, runAsGroup: 10001 }
      containers:
        - name: server
          image: mstypography
          command: ["mst-server"]
          args: ["--keep-days", "30"]
          env:
            - name: MST_BIND
              value: "0.0.0.0:8080"
            - name: MST_DATABASE_URL
              valueFrom: { secretKeyRef: { name: mst-secrets, key: database-url } }
            - name: MST_ADMIN_KEY
              valueFrom: { secretKeyRef: { name: mst-secrets, key: admin-key } }
            - name: RUST_LOG
              value: info
          ports:
            - { name: http, containerPort: 8080 }
          readinessProbe:
            httpGet: { path: /readyz, port: http }
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            httpGet: { path: /healthz, port: http }
            periodSeconds: 10
            failureThreshold: 3
          resources:
            requests: { cpu: 500m, memory: 512Mi }
            limits: { memory: 2Gi }
          securityContext: { allowPrivilegeEscalation: false, readOnlyRootFilesystem: false }
---
apiVersion: v1
kind: Service
metadata:
  name: mst-server
spec:
  selector: { app.kubernetes.io/name: mst-server }
  ports:
    - { name: http, port: 80, targetPort: http }
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: mst-server
spec:
  minAvailable: 1
  selector:
    matchLabels: { app.kubernetes.io/name: mst-server }
