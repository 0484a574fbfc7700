#!/usr/bin/env bash
# Build gimbal (release) and start the service on its embedded default: an SQLite file,
# ./gimbal.db, on http://127.0.0.1:8080. Extra arguments go to `gimbal serve`.
# Installs the missing Debian packages first (deploy/install-deps.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release
exec build/release/gimbal serve "$@"
