#!/usr/bin/env bash
# The dashboard's browser test (tests/browser/dashboard.test.mjs): headless Debian
# chromium driven by playwright-core, against the gimbal program given (default
# build/release/gimbal). Installs the pinned node modules (package-lock.json) into
# tests/browser/node_modules when they are missing or not the locked versions
# (tests/node_modules.sh); the browser is Debian's, installed by
# deploy/install-deps.sh --browser. Screenshots go to build/browser/.
#
# usage: tests/browser/run.sh [path/to/gimbal]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
gimbal="$(realpath "${1:-$root/build/release/gimbal}")"
cd "$root/tests/browser"

bash "$root/tests/node_modules.sh"

GIMBAL="$gimbal" GB_BROWSER_ARTIFACTS="$root/build/browser" \
  node --test --test-reporter=spec dashboard.test.mjs basin.test.mjs
