#!/usr/bin/env bash
# Install everything rliac needs on a fresh machine: the system library that
# open3d loads, a virtual environment with the project and its extras, and
# the npm packages of the Foxglove interop test. Idempotent and quiet when
# everything is already there.
set -euo pipefail
cd "$(dirname "$0")/.."

VENV=${VENV:-.venv}
PYTHON=${PYTHON:-python3}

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

if [ ! -x "$VENV/bin/python" ]; then
  echo "setup: creating $VENV" >&2
  "$PYTHON" -m venv "$VENV"
fi
stamp="$VENV/.rliac-installed"
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  echo "setup: installing rliac and its dependencies into $VENV" >&2
  "$VENV/bin/python" -m pip install -q --upgrade pip
  "$VENV/bin/python" -m pip install -q -e '.[dev,dist,web,cnn]'
  touch "$stamp"
fi
"$VENV/bin/python" - <<'PY'
import cv2, open3d  # noqa: F401  (fails loudly when a system library is missing)
assert hasattr(cv2, "ximgproc"), "cv2.ximgproc missing: another OpenCV wheel replaced opencv-contrib-python-headless"
PY

if command -v npm >/dev/null 2>&1 && [ ! -d tests/interop/node_modules ]; then
  echo "setup: installing the Foxglove interop test packages (npm)" >&2
  (cd tests/interop && npm install --no-audit --no-fund --silent)
fi
