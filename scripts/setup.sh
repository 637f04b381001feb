#!/usr/bin/env bash
# Installs every Debian 12 package Relief needs to build, test and run, and
# the official BIDS validator (npm) that the data tests run.
# Idempotent: packages already present are left alone. Runs as root, or
# re-runs itself through sudo.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  clang libclang-rt-14-dev clang-format
  libglfw3-dev libglm-dev libepoxy-dev libgl1-mesa-dri libegl1 mesa-utils
  libopenimageio-dev openimageio-tools libspng-dev libdeflate-dev libisal-dev
  libceres-dev libboost-math-dev libtbb-dev
  libtomlplusplus-dev nlohmann-json3-dev libcli11-dev libssl-dev
  libimgui-dev libtinyobjloader-dev
  libplplot-dev plplot-driver-cairo libcairo2-dev
  libgtest-dev libgmock-dev libbenchmark-dev libx11-dev
  xvfb xauth xdotool x11-apps imagemagick
  python3 python3-numpy python3-scipy python3-statsmodels python3-pil
  pybind11-dev python3-pytest python3-pandas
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

# Node.js and npm (for the BIDS validator) from Debian, unless a Node.js is
# already installed (another distribution's nodejs package brings its npm).
command -v node >/dev/null || missing+=(nodejs)
command -v npm >/dev/null || missing+=(npm)

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed"
else
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The BIDS validator, pinned (version and SHA-512 of the npm tarball), in
# build/tools/node_modules/bids-validator. Its CLI is one self-contained
# bundle, so only the files it runs are unpacked (12 MB, against 700 MB for
# `npm install` with the dependencies it declares); it runs offline on
# Debian 12's Node.js 18 and on Node.js 20.
validator_version=1.15.0
validator_sha512=819d145132c1b792f79ee84b89afd57ef2b939a334ca84c13c9bc6982e2c950f320f3a5a9d664e1c7052f8f02e6b4ae243b0b06b9d47111fc59ddf6fd7b30753
tools="$(cd "$(dirname "$0")/.." && pwd)/build/tools"
validator="$tools/node_modules/bids-validator"
if [ "$(node "$validator/bin/bids-validator" --version 2>/dev/null)" != "$validator_version" ]; then
  echo "setup: installing bids-validator $validator_version"
  work=$(mktemp -d)
  trap 'rm -rf "$work"' EXIT
  (cd "$work" && npm pack --silent --cache "$work/cache" \
     "bids-validator@$validator_version" >/dev/null)
  echo "$validator_sha512  $work/bids-validator-$validator_version.tgz" | sha512sum -c --quiet
  rm -rf "$validator"
  mkdir -p "$validator"
  tar xzf "$work/bids-validator-$validator_version.tgz" -C "$validator" \
    --strip-components=1 package/package.json package/bin package/dist/commonjs/cli.js
  [ "$(node "$validator/bin/bids-validator" --version)" = "$validator_version" ]
fi
echo "setup: done"
