#!/usr/bin/env bash
# Install the Debian 12 packages that building, running and testing gimbal need,
# when they are missing. Idempotent: does nothing when everything is present.
# Usage: deploy/install-deps.sh            (as root, or with sudo available)
#        deploy/install-deps.sh --browser  (also Debian's chromium, for the dashboard's
#                                           browser test; it runs on the machine's Node.js 20,
#                                           newer than Debian 12's nodejs, see tests/browser/run.sh)
#        deploy/install-deps.sh --fuzz     (also clang and its libFuzzer, for tests/fuzz)
set -euo pipefail

pkgs=(
  build-essential cmake pkg-config        # toolchain
  libgsl-dev                              # core: numerics
  liblapacke-dev libopenblas-dev          # core: dense LU and eigenvalues of ihb
  libjansson-dev                          # api: JSON
  zlib1g-dev                              # api: deflate of basin labels
  libmicrohttpd-dev libsqlite3-dev        # server: HTTP, store
  libgnutls28-dev                         # server: SHA-256 (gnutls_hash_fast)
  openmpi-bin libopenmpi-dev              # gimbal run --mpi (optional at build; tests need it)
  curl sqlite3 python3                    # integration tests
  systemd                                 # systemd-analyze: deploy/gimbal.service's check
)
for opt in "$@"; do
  case "$opt" in
    --browser) pkgs+=(chromium) ;;        # tests/browser: headless, driven by playwright-core
    --fuzz) pkgs+=(clang libclang-rt-14-dev) ;;  # tests/fuzz: libFuzzer
  esac
done

missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "deploy/install-deps.sh: installing ${missing[*]}" >&2
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
