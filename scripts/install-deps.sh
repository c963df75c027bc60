#!/usr/bin/env bash
# Idempotent dependency installer for graspd on Debian 12 (bookworm).
# Installs only what is missing; safe to run repeatedly. Both README commands call it.
set -euo pipefail

PKGS=(
  build-essential cmake ninja-build ccache pkg-config git
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  libeigen3-dev libpcl-dev libfcl-dev libccd-dev libopencv-dev
  libspdlog-dev libfmt-dev libgtest-dev libgmock-dev libbenchmark-dev libode-dev
  libabsl-dev libcli11-dev nlohmann-json3-dev libnanoflann-dev libqhull-dev
  liblbfgspp-dev libopenmpi-dev python3-grpcio python3-protobuf
)

missing=()
for p in "${PKGS[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
# One update per run, only when something is missing.
$SUDO apt-get update -qq
$SUDO apt-get install -y --no-install-recommends "${missing[@]}"
