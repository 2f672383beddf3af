# shadergrade image: Debian 12 (Mesa 22.3 with llvmpipe, EGL and OSMesa) and the project: the grading CLI,
# the service (`serve`) and the scale-out worker (`worker`).
#   docker build -f docker/Dockerfile -t shadergrade .
#   docker run --rm -v "$PWD/submission:/submission:ro" shadergrade grade /submission
#   docker compose -f docker/compose.yaml up      # service + worker + PostgreSQL + Redis
FROM python:3.11-slim-bookworm
RUN apt-get update \
 && apt-get install -y --no-install-recommends libegl1 libegl-mesa0 libgl1 libgl1-mesa-dri libosmesa6 \
 && rm -rf /var/lib/apt/lists/*
RUN useradd --create-home --uid 1000 shadergrade
WORKDIR /opt/shadergrade
COPY pyproject.toml README.md ./
COPY grader ./grader
COPY server ./server
COPY reference_shaders ./reference_shaders
COPY scenes ./scenes
COPY examples ./examples
RUN pip install --no-cache-dir -e '.[server]'
ENV LP_NUM_THREADS=1 SHADERGRADE_DATA_DIR=/var/lib/shadergrade
RUN mkdir -p /var/lib/shadergrade && chown shadergrade /var/lib/shadergrade
USER shadergrade
ENTRYPOINT ["shadergrade"]
CMD ["grade", "examples/submission"]
