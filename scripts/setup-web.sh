#!/usr/bin/env bash
# Install what the web build needs, idempotently (a fresh machine or CI):
#   scripts/setup-web.sh           rustup target + wasm-pack (+ binaryen's wasm-opt if apt is there)
#   scripts/setup-web.sh --browser also Debian's chromium and the test's node packages
set -euo pipefail
cd "$(dirname "$0")/.."

want_browser=0
for a in "$@"; do
  case "$a" in
    --browser) want_browser=1 ;;
    *) echo "usage: $0 [--browser]" >&2; exit 2 ;;
  esac
done

have() { command -v "$1" >/dev/null 2>&1; }
as_root() { if [ "$(id -u)" = 0 ]; then "$@"; elif have sudo; then sudo "$@"; else return 1; fi; }
apt_updated=0
apt_install() {
  have apt-get || return 1
  if [ "$apt_updated" = 0 ]; then as_root apt-get update -qq || return 1; apt_updated=1; fi
  DEBIAN_FRONTEND=noninteractive as_root apt-get install -y -qq "$@"
}

if ! rustup target list --installed 2>/dev/null | grep -qx wasm32-unknown-unknown; then
  echo "setup-web: adding the rust target wasm32-unknown-unknown"
  rustup target add wasm32-unknown-unknown
fi

if ! have wasm-pack; then
  echo "setup-web: installing wasm-pack with cargo (a few minutes)"
  cargo install wasm-pack
fi

# wasm-opt shrinks and speeds up the module; wasm-pack's own download of it does not work
# offline, so the build runs it itself when it is installed (optional).
if ! have wasm-opt; then
  apt_install binaryen || echo "setup-web: no wasm-opt (binaryen); the wasm is used unoptimised"
fi

if [ "$want_browser" = 1 ]; then
  if ! have chromium; then
    echo "setup-web: installing Debian's chromium"
    apt_install chromium || { echo "setup-web: cannot install chromium" >&2; exit 1; }
  fi
  if ! have node || ! have npm; then
    apt_install nodejs npm || { echo "setup-web: node and npm are needed for the browser test" >&2; exit 1; }
  fi
  # playwright-core drives chromium; vite builds the npm package's consumer app (the lock pins both).
  if [ ! -d tests/browser/node_modules/playwright-core ] || [ ! -f tests/browser/node_modules/vite/bin/vite.js ]; then
    (cd tests/browser && npm ci --no-audit --no-fund)
  fi
fi
