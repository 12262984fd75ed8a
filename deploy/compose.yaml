# deploy/compose.yaml: PostgreSQL and two drilldyn nodes sharing it, behind nginx.
#   podman build -t drilldyn -f deploy/Containerfile .
#   podman-compose -f deploy/compose.yaml up -d      (or: docker compose -f ... up -d)
#   podman-compose -f deploy/compose.yaml exec node1 \
#       drilldyn keys create --role submit --store postgresql://drilldyn:drilldyn@db/drilldyn
# Then http://127.0.0.1:8080/ is either node: jobs, batches, uploads, keys and the result
# cache live in PostgreSQL (--store), each node's volume holds only local scratch (copies
# of uploads its jobs read). Stop one node and the other carries on; the jobs it was running
# run again on the other once their 30 s leases expire. Change the password before use.
services:
  db:
    image: docker.io/library/postgres:15
    environment:
      POSTGRES_USER: drilldyn
      POSTGRES_PASSWORD: drilldyn
      POSTGRES_DB: drilldyn
    volumes:
      - db-data:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD", "pg_isready", "-U", "drilldyn", "-d", "drilldyn"]
      interval: 2s
      retries: 30
    restart: unless-stopped

  node1: &node
    image: localhost/drilldyn:latest
    # the image's entrypoint adds --config, --listen 0.0.0.0:8080 and --data
    command: ["--store", "postgresql://drilldyn:drilldyn@db/drilldyn"]
    volumes:
      - node1-scratch:/var/lib/drilldyn
    depends_on:
      db:
        condition: service_healthy
    restart: unless-stopped

  node2:
    <<: *node
    volumes:
      - node2-scratch:/var/lib/drilldyn

  nginx:
    image: docker.io/library/nginx:1.25
    ports:
      - "127.0.0.1:8080:80"
    volumes:
      - ./nginx-nodes.conf:/etc/nginx/conf.d/default.conf:ro
    depends_on: [node1, node2]
    restart: unless-stopped

volumes:
  db-data:
  node1-scratch:
  node2-scratch:
