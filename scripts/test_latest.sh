#!/usr/bin/env bash
# make test-latest: resolve today's newest versions of every dependency (ignoring the lock) into a
# throwaway virtual environment and run the whole suite (ruff, mypy, pytest) with it, so that a
# lock refresh (make lock) is tried before it lands. Prints what differs from the lock first.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
env_dir=$(mktemp -d /tmp/rliac-latest.XXXXXX)
trap 'rm -rf "$env_dir"' EXIT
echo "test-latest: resolving today's versions into $env_dir (not the lock)" >&2
"$PYTHON" -m venv "$env_dir"
"$env_dir/bin/python" -m pip install -q --disable-pip-version-check --upgrade pip
"$env_dir/bin/python" -m pip install -q --disable-pip-version-check -e '.[dev,dist,web,cnn]'
"$env_dir/bin/python" tools/lock.py venv || echo "test-latest: the versions above differ from requirements.txt (make lock adopts them)" >&2
"$env_dir/bin/ruff" check .
"$env_dir/bin/ruff" format --check .
"$env_dir/bin/mypy" rliac_data rliac_eval converters annotations tools
"$env_dir/bin/pytest" -q -n 2 -p no:cacheprovider
