#!/usr/bin/env bash
# Install everything rliac needs on a fresh machine, exactly as locked:
# - Debian packages (not lockable: apt serves what the distribution has today): libusb-1.0,
#   which open3d loads, and chromium, which the annotator's browser tests drive; their
#   versions are checked against the least this project relies on;
# - a virtual environment holding exactly requirements.txt (pip-compile's output, exact
#   pins and sha256 hashes; torch is the CPU file 2.13.0+cpu that pip finds on this machine's
#   disk, pinned by that file's hash), then the project itself, editable, without dependencies;
# - the npm packages of the Foxglove interop test, exactly as tests/interop/package-lock.json
#   says (npm ci).
# Idempotent and quiet when everything is already there.
set -euo pipefail
cd "$(dirname "$0")/.."

VENV=${VENV:-.venv}
PYTHON=${PYTHON:-python3}
LOCK=requirements.txt
CHROMIUM_MIN=120   # Playwright drives Debian's chromium over CDP; older majors lack what it uses

need_apt=()
# grep reads the whole list: with pipefail, grep -q's early exit gives ldconfig a SIGPIPE
# and the check failed now and then, reinstalling a package already there
ldconfig -p 2>/dev/null | grep 'libusb-1.0.so.0' >/dev/null || need_apt+=(libusb-1.0-0)
# the browser the annotator's tests drive (Playwright cannot download its own here)
[ -x /usr/bin/chromium ] || need_apt+=(chromium)
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "setup: installing ${need_apt[*]} (apt)" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_apt[@]}" >/dev/null
fi
chromium_major=$(/usr/bin/chromium --version 2>/dev/null | sed -n 's/^Chromium \([0-9]*\)\..*/\1/p')
if [ -z "$chromium_major" ] || [ "$chromium_major" -lt "$CHROMIUM_MIN" ]; then
  echo "setup: Debian's chromium is '${chromium_major:-missing}', the browser tests need major >= $CHROMIUM_MIN" >&2
  exit 1
fi

if [ ! -x "$VENV/bin/python" ]; then
  echo "setup: creating $VENV" >&2
  "$PYTHON" -m venv "$VENV"
fi
"$VENV/bin/python" - <<'PY'
import sys
if sys.version_info[:2] < (3, 11):
    sys.exit(f"setup: Python {sys.version.split()[0]} is too old: rliac needs 3.11 or newer (requires-python)")
PY
stamp="$VENV/.rliac-installed"
want=$(cat "$LOCK" pyproject.toml setup.py | sha256sum | cut -c1-16)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "setup: installing exactly $LOCK ($(grep -c '^[A-Za-z0-9].*==' "$LOCK") pinned packages, hashes checked) into $VENV" >&2
  # -qq: errors only (pip warns about every index location of the machine's configuration)
  "$VENV/bin/python" -m pip install -qq --disable-pip-version-check --require-hashes --no-deps -r "$LOCK"
  log=$("$VENV/bin/python" -m pip install -qq --disable-pip-version-check --no-deps --no-build-isolation -e . 2>&1) \
    || { echo "$log" >&2; exit 1; }
  "$VENV/bin/python" tools/lock.py venv --remove-extra
  echo "setup: Debian packages (apt; not lockable, checked): chromium $(/usr/bin/chromium --version 2>/dev/null | cut -d" " -f2), libusb-1.0-0 $(dpkg-query -W -f="\${Version}" libusb-1.0-0 2>/dev/null || echo "(not from apt)")" >&2
  echo "$want" > "$stamp"
fi
"$VENV/bin/python" - <<'PY'
import cv2, open3d  # noqa: F401  (fails loudly when a system library is missing)
if not hasattr(cv2, "ximgproc"):
    raise SystemExit("setup: cv2.ximgproc missing: another OpenCV wheel replaced opencv-contrib-python-headless")
PY

if command -v npm >/dev/null 2>&1; then
  lock_js=tests/interop/package-lock.json
  if [ ! -f tests/interop/node_modules/.package-lock.json ] || [ "$lock_js" -nt tests/interop/node_modules/.package-lock.json ]; then
    echo "setup: installing the Foxglove interop test packages exactly as $lock_js says (npm ci)" >&2
    (cd tests/interop && npm ci --no-audit --no-fund --silent)
  fi
fi
