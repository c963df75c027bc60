# docker compose -f deploy/compose.yaml up   (after building graspd:dev, see deploy/Dockerfile)
services:
  graspd:
    image: graspd:dev
    ports: ["50051:50051"]
    volumes:
      - ../models/zoo:/models:ro
    stop_signal: SIGTERM
    stop_grace_period: 20s
    healthcheck:
      test: ["CMD", "/usr/local/bin/graspctl", "--target", "127.0.0.1:50051", "health"]
      interval: 10s
      timeout: 3s
      retries: 3
