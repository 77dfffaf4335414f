#!/usr/bin/env bash
# The test command: set-up, then every test of the workspace.
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/setup.sh
deploy/models.sh
cargo test --workspace --locked "$@"
