#!/usr/bin/env bash
# Installs schemathesis (PyPI, pinned) into a venv under $MST_TOOLS (default ./tools)
# for the OpenAPI conformance test (tests/tests/openapi.rs), and is idempotent: a second
# run with that version in place does nothing. Prints the st executable's path last.
set -euo pipefail
cd "$(dirname "$0")/.."
version=4.32.5
dir="${MST_TOOLS:-tools}"
mkdir -p "$dir"
dir="$(cd "$dir" && pwd)"
venv="$dir/schemathesis-$version"
if [ ! -x "$venv/bin/st" ] || [ "$("$venv/bin/python" -c 'import importlib.metadata as m; print(m.version("schemathesis"))' 2>/dev/null)" != "$version" ]; then
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check "schemathesis==$version"
  echo "schemathesis: installed $version in $venv" >&2
else
  echo "schemathesis: $version ready in $venv" >&2
fi
echo "$venv/bin/st"
