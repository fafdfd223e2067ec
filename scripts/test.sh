#!/usr/bin/env bash
# The one test command (README): installs what the tests need on a fresh
# machine, then format, lint with warnings as errors, the viewer's build and
# type check, and every test. Needs a Rust toolchain (rustup) and Node.js.
set -euo pipefail
cd "$(dirname "$0")/.."
rustup component add rustfmt clippy >/dev/null 2>&1 || true
# Headless Chromium for the viewer's browser test (Debian package).
if ! command -v chromium >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "== installing chromium (viewer test)"
    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else
    echo "warning: chromium not found and cannot be installed here; the browser test will be skipped" >&2
  fi
fi
echo "== cargo fmt --check"
cargo fmt --all -- --check
echo "== cargo clippy (warnings are errors)"
cargo clippy --workspace --all-targets --release -- -D warnings
if command -v npm >/dev/null 2>&1; then
  echo "== viewer: npm ci, build, type check; the committed page must be the built one"
  (cd viewer && npm ci --no-audit --no-fund --loglevel=error && npm run build --silent && npm test --silent)
  git diff --exit-code -- viewer/dist/index.html
fi
echo "== cargo test"
cargo test --workspace --release

# ---------------------------------------------------------------------------
# Python package (docs/python.md): a virtual environment in .venv, the build
# and test tools from PyPI, `pip install .` (maturin builds crates/muslin-py),
# then pytest (API, numpy views, errors, stubs, batches on the local engine
# and on a Dask cluster started by the tests). Needs Python >= 3.9.
# ---------------------------------------------------------------------------
echo "== python: venv, pip install . (maturin), pytest"
PYTHON=${PYTHON:-python3}
if ! command -v "$PYTHON" >/dev/null 2>&1; then
  echo "error: $PYTHON not found: the Python tests need Python >= 3.9 (set PYTHON)" >&2
  exit 1
fi
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install -q --disable-pip-version-check \
  "maturin>=1.5,<2" "pytest>=7" "numpy>=1.21" "tqdm>=4" "mypy>=1.5" "dask[distributed]>=2023.1"
.venv/bin/python -m pip install -q --disable-pip-version-check .
.venv/bin/python -m pytest -q python/tests
