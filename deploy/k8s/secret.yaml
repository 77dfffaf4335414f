# Replace every value before applying (or manage this Secret with your secret store).
# database-url: the PostgreSQL every replica shares; TLS and pool size in the URL.
# admin-key: the admin's bearer key on every replica (24 to 128 characters).
# worker-key: a key with role worker (POST /v1/admin/users {"name":"workers","role":"worker"}).
apiVersion: v1
kind: Secret
metadata:
  name: mst-secrets
type: Opaque
stringData:
  database-url: postgres://mst:CHANGE-ME@postgres.example.internal:5432/mst?sslmode=verify-full&max_connections=16
  admin-key: CHANGE-ME-to-a-long-random-admin-key
  worker-key: CHANGE-ME-to-the-worker-key
