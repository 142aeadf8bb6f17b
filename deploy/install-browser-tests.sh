#!/usr/bin/env bash
# The browser tests' and benchmarks' automation library (playwright-core, pinned by
# tests/web/package-lock.json), from the npm registry, once: it drives Debian's chromium and
# never downloads a browser. deploy/install-deps.sh runs it after the packages;
# bench/run-suite.sh --no-build runs it on its own (a new worktree has no node_modules).
set -euo pipefail
web_tests="$(cd "$(dirname "$0")/../tests/web" && pwd)"
if [ ! -d "$web_tests/node_modules/playwright-core" ]; then
  echo "install-browser-tests: npm ci in tests/web (playwright-core)"
  PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --prefix "$web_tests" --no-audit --no-fund --loglevel=error
fi
