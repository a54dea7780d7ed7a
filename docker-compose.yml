# PostgreSQL, the API, Dask workers and the Dask scheduler, configured with the
# service's own settings names (README, "Settings"). The API and the workers
# share the data volume at the same path: job payloads name files by path.
# Two secrets come from the environment (URL-safe characters: the password goes into a URL):
#
#   export SHM_DB_PASSWORD=$(python3 -c 'import secrets; print(secrets.token_urlsafe(24))')
#   export SHM_ADMIN_KEY=$(python3 -c 'import secrets; print("shm_" + secrets.token_urlsafe(32))')
#   docker compose up
#
# tests/service/test_service_compose.py validates this file against the compose specification's schema.
x-shm-settings: &shm-settings
  SHM_DATABASE_URL: postgresql+psycopg://shm:${SHM_DB_PASSWORD:?set SHM_DB_PASSWORD}@postgres:5432/shm
  SHM_DATA_DIR: /data
  SHM_DASK_SCHEDULER: tcp://dask-scheduler:8786
  SHM_MAX_UPLOAD_BYTES: "2147483648"
  SHM_LOG_LEVEL: INFO

# the image's python does the HTTP probes (the slim image has no curl)
x-probe: &probe
  interval: 10s
  timeout: 5s
  retries: 5
  start_period: 30s

services:
  postgres:
    image: postgres:16
    restart: unless-stopped
    environment:
      POSTGRES_USER: shm
      POSTGRES_PASSWORD: ${SHM_DB_PASSWORD:?set SHM_DB_PASSWORD}
      POSTGRES_DB: shm
    volumes:
      - pg-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U shm -d shm"]
      interval: 5s
      timeout: 5s
      retries: 20

  dask-scheduler:
    build: .
    restart: unless-stopped
    command: ["dask", "scheduler", "--host", "0.0.0.0", "--port", "8786", "--no-dashboard",
              "--dashboard-address", ":8787"]
    healthcheck:
      # the scheduler's HTTP server answers /health even without the dashboard
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8787/health', timeout=4)"]
      <<: *probe

  worker:
    build: .
    restart: unless-stopped
    # one worker process per container, two containers: each has its own healthcheck and restart
    command: ["dask", "worker", "tcp://dask-scheduler:8786", "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
              "--dashboard-address", ":8789"]
    deploy:
      replicas: 2
    environment:
      <<: *shm-settings
    volumes:
      - shm-data:/data
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8789/health', timeout=4)"]
      <<: *probe
    depends_on:
      dask-scheduler:
        condition: service_healthy

  api:
    build: .
    restart: unless-stopped
    command: ["shm", "serve", "--host", "0.0.0.0", "--port", "8000"]
    environment:
      <<: *shm-settings
      SHM_ADMIN_KEY: ${SHM_ADMIN_KEY:?set SHM_ADMIN_KEY to bootstrap the first admin key}
    ports:
      - "8000:8000"
    volumes:
      - shm-data:/data
    healthcheck:
      # unhealthy when the API answers "degraded" (its database unreachable), not only when it is down
      test: ["CMD", "python", "-c", "import json, sys, urllib.request; sys.exit(json.load(urllib.request.urlopen('http://127.0.0.1:8000/api/v1/health', timeout=4))['status'] != 'ok')"]
      <<: *probe
    depends_on:
      postgres:
        condition: service_healthy
      dask-scheduler:
        condition: service_healthy
      worker:
        condition: service_started

volumes:
  pg-data:
  shm-data:
