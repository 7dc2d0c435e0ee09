#!/usr/bin/env bash
# One command from a fresh machine to the demo: installs what is missing, builds, then runs the main
# job on the bundled sample (deploy/demo/splash-flip-32, a quarter-resolution Mantaflow splash).
# Until the REST server lands the main job is the batch CLI: it validates every frame, detects the
# space-time features, picks one and copies it into a clip file with its stamps.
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
run pick "$demo" --frame 12 --vertex 8000
run copy "$demo" --frame 12 --vertex 8000 --out "$out/wave.stsclip"
run clip info "$out/wave.stsclip"
run clip stamps "$out/wave.stsclip" --out "$out/stamps"
echo
echo "Open $out/stamps/thumbnail.png to see the copied feature."
