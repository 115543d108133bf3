#!/usr/bin/env bash
# Sets up the driver's environment (quick when it is up to date), then runs its tests.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
"$here/setup.sh"
exec "$here/.venv/bin/python" -m unittest discover "$@" -s "$here/tests"
