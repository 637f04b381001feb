#!/usr/bin/env bash
# Installs every Debian 12 package Relief needs to build, test and run.
# Idempotent: packages already present are left alone. Runs as root, or
# re-runs itself through sudo.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  clang libclang-rt-14-dev clang-format
  libglfw3-dev libglm-dev libepoxy-dev libgl1-mesa-dri libegl1 mesa-utils
  libopenimageio-dev openimageio-tools
  libceres-dev libboost-math-dev libtbb-dev
  libtomlplusplus-dev nlohmann-json3-dev libcli11-dev libssl-dev
  libimgui-dev libtinyobjloader-dev
  libplplot-dev plplot-driver-cairo libcairo2-dev
  libgtest-dev libgmock-dev libbenchmark-dev libx11-dev
  xvfb xauth xdotool x11-apps imagemagick
  python3 python3-numpy python3-scipy python3-statsmodels
)

if [ "$(id -u)" -ne 0 ]; then
  exec sudo "$0" "$@"
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
  exit 0
fi

echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "setup: done"
