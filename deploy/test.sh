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
# The end-to-end tests start the real binaries: build them first.
cargo build --workspace --bins --locked
cargo test --workspace --locked "$@"
# Lints: the workspace's [workspace.lints] and clippy, warnings as errors.
cargo clippy --workspace --all-targets --locked -- -D warnings
# The studio's modules under plain Node (no npm install): event stream, mask, API client.
node --test server/studio/tests/*.test.mjs
# The studio in a real browser against the real server.
MST_BUILD=debug deploy/browser-test.sh
