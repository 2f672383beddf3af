# The service with Celery workers on Redis and PostgreSQL.  Set SHADERGRADE_SECRET_KEY (at least 32
# characters) in the environment or an .env file; put a TLS proxy in front before opening port 8000.
#   SHADERGRADE_SECRET_KEY=$(python3 -c 'import secrets; print(secrets.token_urlsafe(32))') \
#     docker compose -f docker/compose.yaml up --scale worker=2
x-shadergrade: &shadergrade
  build: { context: .., dockerfile: docker/Dockerfile }
  environment: &environment
    SHADERGRADE_DATABASE_URL: postgresql://shadergrade@postgres/shadergrade
    SHADERGRADE_QUEUE: celery
    SHADERGRADE_BROKER_URL: redis://redis:6379/0
    SHADERGRADE_SECRET_KEY: ${SHADERGRADE_SECRET_KEY:?set SHADERGRADE_SECRET_KEY}
  volumes: [data:/var/lib/shadergrade]  # feedback images: written by workers, served by the service
  depends_on: [postgres, redis]

services:
  web:
    <<: *shadergrade
    command: ["serve"]
    environment:
      <<: *environment
      SHADERGRADE_HOST: 0.0.0.0
      SHADERGRADE_PUBLIC: "1"
      SHADERGRADE_PUBLIC_URL: ${SHADERGRADE_PUBLIC_URL:-http://localhost:8000}  # the TLS proxy's https:// address
    ports: ["8000:8000"]
  worker:
    <<: *shadergrade
    command: ["worker"]
  postgres:
    image: postgres:16
    environment: { POSTGRES_USER: shadergrade, POSTGRES_DB: shadergrade, POSTGRES_HOST_AUTH_METHOD: trust }
    volumes: [postgres:/var/lib/postgresql/data]
  redis:
    image: redis:7

volumes:
  data:
  postgres:
