#!/usr/bin/env bash
# The dashboard's browser test (tests/browser/dashboard.test.mjs): headless Debian
# chromium driven by playwright-core, against the gimbal program given (default
# build/release/gimbal). Installs the pinned node modules (package-lock.json) into
# tests/browser/node_modules when they are missing or not the locked version; the
# browser is Debian's, installed by deploy/install-deps.sh --browser. Screenshots go to
# build/browser/.
#
# usage: tests/browser/run.sh [path/to/gimbal]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
gimbal="$(realpath "${1:-$root/build/release/gimbal}")"
cd "$root/tests/browser"

major="$(node -p 'process.versions.node.split(".")[0]' 2>/dev/null || echo 0)"
if [ "$major" -lt 20 ]; then
  echo "tests/browser: needs Node.js 20 or later for playwright-core (found: $(node --version 2>/dev/null || echo none); Debian 12's nodejs package is 18)" >&2
  exit 1
fi
locked="$(node -p 'require("./package-lock.json").packages["node_modules/playwright-core"].version')"
have="$(node -p 'try { require("./node_modules/playwright-core/package.json").version } catch (e) { "" }')"
if [ "$have" != "$locked" ]; then
  echo "tests/browser: npm ci (playwright-core $locked)" >&2
  npm ci --no-audit --no-fund --ignore-scripts --loglevel=error >&2
fi

GIMBAL="$gimbal" GB_BROWSER_ARTIFACTS="$root/build/browser" \
  node --test --test-reporter=spec dashboard.test.mjs
