#!/usr/bin/env bash
# The studio's browser test (issue 6): Debian's chromium, driven by playwright-core
# from npm, against the real mst-server with two embedded workers on a fresh store,
# signing in with the one-time link the server prints at start.
#   bash deploy/browser-test.sh        (screenshots land in tests/browser/screenshots/)
# Never downloads a browser build: it uses /usr/bin/chromium, installing it with apt if
# it is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD

if [ ! -x /usr/bin/chromium ]; then
  sudo=""
  [ "$(id -u)" = 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -q
  $sudo apt-get install -y -q --no-install-recommends chromium
fi

(cd tests/browser && npm ci --no-audit --no-fund --loglevel=error)

# MST_BUILD=debug reuses the test build (deploy/test.sh); the default is release.
if [ "${MST_BUILD:-release}" = debug ]; then
  cargo build -p mst-server
  bin="${CARGO_TARGET_DIR:-$root/target}/debug/mst-server"
else
  cargo build --release -p mst-server
  bin="${CARGO_TARGET_DIR:-$root/target}/release/mst-server"
fi

data=$(mktemp -d)
profile=$(mktemp -d)
"$bin" --embedded-workers 2 --bind 127.0.0.1:0 --data "$data" >"$data/stdout.log" 2>"$data/stderr.log" &
pid=$!
cleanup() {
  kill -TERM "$pid" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
  rm -rf "$data" "$profile"
}
trap cleanup EXIT

url=""
for _ in $(seq 1 300); do
  url=$(grep -o 'listening on http://[0-9.:]*' "$data/stdout.log" | head -n1 | sed 's/^listening on //' || true)
  [ -n "$url" ] && break
  if ! kill -0 "$pid" 2>/dev/null; then
    echo "mst-server exited before listening:" >&2
    cat "$data/stderr.log" >&2
    exit 1
  fi
  sleep 0.1
done
[ -n "$url" ] || { echo "mst-server printed no address" >&2; exit 1; }
# The one-time studio sign-in link, as a person would copy it from the terminal.
signin=$(grep -o 'http://[0-9.:]*/#signin=[0-9a-f]*' "$data/stdout.log" | head -n1 || true)
[ -n "$signin" ] || { echo "mst-server printed no sign-in link" >&2; cat "$data/stdout.log" >&2; exit 1; }
echo "mst-server at $url (data $data)"

status=0
MST_URL="$url" MST_SIGNIN_URL="$signin" MST_DATA="$data" MST_PROFILE="$profile" node --test --test-reporter=spec tests/browser/studio.test.mjs || status=$?
if [ "$status" != 0 ]; then
  echo "---- mst-server stderr (last 40 lines) ----" >&2
  tail -n 40 "$data/stderr.log" >&2
fi
exit "$status"
