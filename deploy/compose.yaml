# MSTypography on one host with containers: PostgreSQL as the shared store, two server
# replicas behind a port each (put your load balancer in front), a CPU worker pool and
# a GPU worker. Secrets come from the environment (or an .env file beside this one):
#   MST_DB_PASSWORD, MST_ADMIN_KEY (24+ characters), MST_WORKER_KEY (create it once with
#   POST /v1/admin/users {"name": "workers", "role": "worker"} and put its key here).
#   docker compose -f deploy/compose.yaml up -d --scale worker-cpu=4
name: mstypography

x-server: &server
  image: mstypography:latest
  build:
    context: ..
    dockerfile: deploy/docker/Dockerfile
  command: ["mst-server", "--keep-days", "30"]
  environment:
    MST_DATABASE_URL: postgres://mst:${MST_DB_PASSWORD:?set MST_DB_PASSWORD}@postgres:5432/mst
    MST_ADMIN_KEY: ${MST_ADMIN_KEY:?set MST_ADMIN_KEY}
    MST_BIND: 0.0.0.0:8080
    RUST_LOG: info
  depends_on:
    postgres:
      condition: service_healthy
  healthcheck:
    test: ["CMD", "curl", "-fsS", "http://127.0.0.1:8080/readyz"]
    interval: 10s
  restart: unless-stopped
  stop_grace_period: 30s

x-worker: &worker
  image: mstypography:latest
  command: ["mst-worker"]
  environment: &worker-env
    MST_SERVER: http://server-a:8080
    MST_KEY: ${MST_WORKER_KEY:?set MST_WORKER_KEY}
    RUST_LOG: info
  depends_on: [server-a, server-b]
  restart: unless-stopped
  # SIGTERM: the worker stops its tasks and hands back its leases.
  stop_grace_period: 30s

services:
  postgres:
    image: postgres:17
    environment:
      POSTGRES_USER: mst
      POSTGRES_PASSWORD: ${MST_DB_PASSWORD:?set MST_DB_PASSWORD}
      POSTGRES_DB: mst
    volumes: ["pgdata:/var/lib/postgresql/data"]
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "mst", "-d", "mst"]
      interval: 5s
      retries: 12
    restart: unless-stopped

  server-a:
    <<: *server
    ports: ["8080:8080"]

  server-b:
    <<: *server
    ports: ["8081:8080"]

  worker-cpu:
    <<: *worker
    environment:
      <<: *worker-env
      MST_KINDS: global,local

  worker-gpu:
    <<: *worker
    image: mstypography-gpu:latest
    build:
      context: ..
      dockerfile: deploy/docker/Dockerfile.gpu
    environment:
      <<: *worker-env
      MST_SERVER: http://server-b:8080
      MST_GPU: "true"
      MST_KINDS: local,global
      NVIDIA_DRIVER_CAPABILITIES: compute,utility,graphics
    deploy:
      resources:
        reservations:
          devices:
            - driver: nvidia
              count: 1
              capabilities: [gpu]

volumes:
  pgdata:
