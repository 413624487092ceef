#!/usr/bin/env bash
# Installs what clothcmp needs from Debian's packages (only what is missing), then
# configures and builds it in build/. Idempotent: with everything present it only
# rebuilds what changed.
#
#   ./scripts/setup.sh            as root, or as a user with sudo
#   CLOTHCMP_WERROR=ON ./scripts/setup.sh    warnings as errors (CI)
set -euo pipefail

cd "$(dirname "$0")/.."

packages=(
  g++ cmake ninja-build pkg-config
  libbullet-dev libeigen3-dev nlohmann-json3-dev libcli11-dev
  libgtest-dev libbenchmark-dev
  libosmesa6-dev libfreetype-dev libpng-dev zlib1g-dev libssl-dev fonts-dejavu-core libnanoflann-dev
  git
  ffmpeg chromium parallel
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  as_root=()
  [ "$(id -u)" -eq 0 ] || as_root=(sudo)
  "${as_root[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

log=$(mktemp)
trap 'rm -f "$log"' EXIT
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCLOTHCMP_WERROR="${CLOTHCMP_WERROR:-OFF}" > "$log" 2>&1 || { cat "$log"; exit 1; }
cmake --build build -j"$(nproc)"
