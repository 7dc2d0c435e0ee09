#!/usr/bin/env bash
# Contract tests of proto/openapi.yaml (openapi.test.mjs: the document and its lint;
# workflow.test.mjs: a real server's answers against it). Installs the pinned npm packages
# (package-lock.json) when node_modules is missing, then runs node's test runner; exits non-zero
# when a test fails. The server binary is $STSCULPT_SERVER_BIN, default ../../build/bin/stsculpt-server.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
    echo "tests/contract: node and npm are required (Node 20 or later)" >&2
    exit 1
fi

if [ ! -d node_modules/@seriousme/openapi-schema-validator ] || [ ! -d node_modules/yaml ] || [ ! -d node_modules/ajv-draft-04 ] || [ ! -d node_modules/ajv-formats ]; then
    npm ci --no-audit --no-fund
fi

exec node --test openapi.test.mjs workflow.test.mjs
