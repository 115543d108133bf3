#!/usr/bin/env bash
# Creates the driver's virtual environment drivers/mujoco/.venv with the exact packages of
# requirements.txt, and makes `python -m apo_mujoco` importable from it in any directory.
# Idempotent: when the environment is already up to date it only checks that, and exits.
# PYTHON=/path/to/python3 chooses the interpreter (default: python3, 3.11 or newer).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/.venv"
requirements="$here/requirements.txt"
# A copy of the requirements the environment was built from: unchanged means up to date.
stamp="$venv/requirements.installed"
python="${PYTHON:-python3}"

fail() {
  echo "setup.sh: $*" >&2
  exit 1
}

if [ -x "$venv/bin/python" ] && [ -f "$stamp" ] && cmp -s "$stamp" "$requirements" &&
  "$venv/bin/python" -c 'import mujoco, numpy, apo_mujoco' 2>/dev/null; then
  exit 0
fi

command -v "$python" >/dev/null 2>&1 || fail "$python not found: install Python 3.11 or newer (or set PYTHON)"
"$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' ||
  fail "$("$python" --version 2>&1) is too old: mujoco needs Python 3.11 or newer (set PYTHON)"

# An environment that no longer runs (its interpreter moved or was removed) is made anew.
if [ -e "$venv" ] && ! "$venv/bin/python" -c '' 2>/dev/null; then
  rm -rf "$venv"
fi
if [ ! -e "$venv" ]; then
  echo "creating $venv"
  if ! "$python" -m venv "$venv" >/dev/null 2>&1; then
    rm -rf "$venv"
    fail "$python cannot create a virtual environment (on Debian: apt-get install python3-venv)"
  fi
fi

echo "installing the pinned packages of $requirements"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-input -r "$requirements" ||
  fail "pip could not install $requirements (see its message above)"

# The driver itself, by a path file (what an editable install amounts to, without a build).
site="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_path("purelib"))')"
echo "$here" >"$site/apo_mujoco.pth"
"$venv/bin/python" -c 'import mujoco, numpy, apo_mujoco' || fail "the environment does not import mujoco, numpy and apo_mujoco"
cp "$requirements" "$stamp"
echo "ready: $venv/bin/python -m apo_mujoco --help"
