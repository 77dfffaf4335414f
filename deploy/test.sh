#!/usr/bin/env bash
# The test command: set-up, then every test of the workspace.
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/setup.sh
# Models for the OCR term (cached): ONNX Runtime and PP-OCR from PyPI.
deploy/models.sh
# schemathesis from PyPI for the OpenAPI conformance test (cached in ./tools).
MST_SCHEMATHESIS=$(deploy/schemathesis.sh)
export MST_SCHEMATHESIS
# PostgreSQL for the shared-store suites (Debian's server; the tests run a throwaway
# cluster of it as an unprivileged user, deploy/with-postgres.sh).
if ! ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1; then
  echo "test: installing postgresql"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends postgresql >/dev/null
fi
# The end-to-end tests start the real binaries: build them first.
cargo build --workspace --bins --locked
deploy/with-postgres.sh cargo test --workspace --locked "$@"
# The service suites again, every server on PostgreSQL instead of SQLite.
MST_TEST_BACKEND=postgres deploy/with-postgres.sh \
  cargo test -p mst-tests --locked --test e2e --test faults --test bad_input --test scheduler --test retention "$@"
# Lints: the workspace's [workspace.lints] and clippy, warnings as errors.
cargo clippy --workspace --all-targets --locked -- -D warnings
# The studio's modules under plain Node (no npm install): event stream, mask, API client.
node --test server/studio/tests/*.test.mjs
# The studio in a real browser against the real server.
MST_BUILD=debug deploy/browser-test.sh
