# The crossing-shm image: the API (shm serve), the Dask scheduler and the Dask workers run from it
# (docker-compose.yml, which also holds their healthchecks and restart policies).
FROM python:3.11-slim

# A system user without a login shell: nothing in the containers runs as root.
RUN groupadd --system shm && useradd --system --gid shm --home-dir /app --no-create-home --shell /usr/sbin/nologin shm
WORKDIR /app

# The dependencies first, from pyproject.toml alone (its lower bounds, no lock): this layer is rebuilt when
# they change, not at every source edit.
COPY pyproject.toml ./
RUN python -c "import tomllib; print('\n'.join(tomllib.load(open('pyproject.toml', 'rb'))['project']['dependencies']))" \
        > /tmp/requirements.txt \
    && pip install --no-cache-dir -r /tmp/requirements.txt \
    && rm /tmp/requirements.txt

# Then the sources, installed without touching the dependencies again.
COPY README.md alembic.ini ./
COPY ingest ingest
COPY sim sim
COPY service service
COPY migrations migrations
RUN pip install --no-cache-dir --no-deps . \
    && mkdir -p /data && chown shm:shm /data

# A named volume mounted on /data starts as a copy of this folder, owned by shm.
ENV SHM_DATA_DIR=/data
USER shm
EXPOSE 8000
CMD ["shm", "serve", "--host", "0.0.0.0", "--port", "8000"]
