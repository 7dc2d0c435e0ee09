#!/usr/bin/env bash
# One command from a fresh machine to the demo: installs what is missing, builds, walks the batch
# CLI through the bundled sample (deploy/demo/splash-flip-32, a quarter-resolution Mantaflow
# splash: detect, pick, copy a feature, write its stamps), then starts the REST server with that
# animation loaded on 127.0.0.1 and prints the URL to open. Ctrl-C stops the server.
# STSCULPT_PORT picks the port (default 8080).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/build.sh"
demo="$root/deploy/demo/splash-flip-32"
out="$root/build/demo"
mkdir -p "$out"
cli="$root/build/bin/stsculpt"
export MESA_SHADER_CACHE_DISABLE=true
run() { echo; echo "== stsculpt $*"; "$cli" "$@"; }
run info "$demo"
run detect "$demo"
run pick "$demo" --frame 17 --vertex 10973
run copy "$demo" --frame 17 --vertex 10973 --out "$out/wave.stsclip"
run clip info "$out/wave.stsclip"
run clip stamps "$out/wave.stsclip" --out "$out/stamps"

port="${STSCULPT_PORT:-8080}"
token="$(od -An -N16 -tx1 /dev/urandom | tr -d ' \n')"
echo
echo "== stsculpt-server --demo on 127.0.0.1:$port"
echo "Open the editor: http://127.0.0.1:$port/?token=$token"
echo "(REST API: proto/openapi.yaml; CLI: proto/cli.md.)"
STSCULPT_ADMIN_TOKEN="$token" exec "$root/build/bin/stsculpt-server" --host 127.0.0.1 --port "$port" \
  --data-root "$root/deploy/demo" --state-dir "$out/state" --demo
