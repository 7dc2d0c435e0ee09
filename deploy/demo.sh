#!/usr/bin/env bash
# One command from a fresh machine to the demo: installs what is missing, builds, then runs the main
# job on the bundled sample (deploy/demo/splash-flip-32, a quarter-resolution Mantaflow splash).
# Until the REST server lands (issue 6) the main job is the batch CLI: it validates every frame and
# prints the sequence summary; then it detects space-time features when detection is built.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/deploy/build.sh"
demo="$root/deploy/demo/splash-flip-32"
echo
echo "== stsculpt info $demo"
"$root/build/bin/stsculpt" info "$demo"
if "$root/build/bin/stsculpt" --help | grep -q '^  detect'; then
  echo
  echo "== stsculpt detect $demo"
  "$root/build/bin/stsculpt" detect "$demo"
fi
