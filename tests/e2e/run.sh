#!/usr/bin/env bash
# Browser end-to-end tests of web_client/ (see editor.test.mjs), the client's keyframe
# evaluation against the server's (keyed.test.mjs) and a page reloaded after a server restart
# going on editing the same paste (reload.test.mjs): installs the pinned npm packages
# when missing (playwright-core here, three in web_client/), then runs node's test runner against a
# real server ($STSCULPT_SERVER_BIN, default build/bin/stsculpt-server) and Debian's chromium
# ($STSCULPT_CHROMIUM, default /usr/bin/chromium; deploy/install-deps.sh installs it).
# Screenshots go to tests/artifacts/e2e/.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
cd "$here"

if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    echo "tests/e2e: node and npm are required (Node 20 or later)" >&2
    exit 1
fi
chromium="${STSCULPT_CHROMIUM:-/usr/bin/chromium}"
if [ ! -x "$chromium" ]; then
    echo "tests/e2e: no chromium at $chromium: run deploy/install-deps.sh" >&2
    exit 1
fi

[ -d node_modules/playwright-core ] || npm ci --no-audit --no-fund
[ -d ../../web_client/node_modules/three ] || (cd ../../web_client && npm ci --no-audit --no-fund)

[ $# -gt 0 ] || set -- editor.test.mjs keyed.test.mjs reload.test.mjs
exec node --test --test-concurrency=1 "$@"
