#!/usr/bin/env bash
# Shared set-up for scripts/test.sh and scripts/try.sh: a virtual environment in .venv with
# usdretime installed editable (plus the test extra). Sourced, not run.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${USDRETIME_VENV:-$here/.venv}"
py="${PYTHON:-python3}"
if ! "$py" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
    echo "usdretime needs Python 3.11 or newer; '$py' is $("$py" --version 2>&1)." >&2
    exit 1
fi
if [ ! -x "$venv/bin/python" ]; then
    "$py" -m venv "$venv"
fi
stamp="$venv/.usdretime-installed"
if [ ! -f "$stamp" ] || [ "$here/pyproject.toml" -nt "$stamp" ]; then
    "$venv/bin/python" -m pip install -q --upgrade pip
    "$venv/bin/python" -m pip install -q -e "$here[test]"
    touch "$stamp"
fi
# Byte-compile the sources, as pip does for a regular install (an editable one is not): where
# PYTHONDONTWRITEBYTECODE is set, every start compiled the ~60 modules it loads again, ~0.1 s of each
# command, each test that runs the CLI and the viewer's start. Up-to-date files are skipped; a file
# edited later is compiled again when it is imported, as always.
"$venv/bin/python" -m compileall -q "$here/usdretime" "$here/viewer" "$here/devices" >/dev/null
export PATH="$venv/bin:$PATH"
