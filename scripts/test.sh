#!/usr/bin/env bash
# Run the whole test suite on a fresh machine: Debian packages for the GL and display tests (as root
# it installs them; otherwise it prints the one apt-get line and stops), a venv, the import, lint and type
# checks, then pytest.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
debs=(xvfb xauth xdotool libegl1 libegl-mesa0 libgl1-mesa-dri libglx-mesa0 libgl1)
missing=()
for d in "${debs[@]}"; do
    dpkg-query -W -f='${Status}' "$d" 2>/dev/null | grep -q "install ok installed" || missing+=("$d")
done
if [ ${#missing[@]} -gt 0 ]; then
    if [ "$(id -u)" = 0 ]; then
        echo "installing Debian packages: ${missing[*]}"
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    else
        echo "The GL and display tests need Debian packages; install them first:" >&2
        echo "  sudo apt-get install -y ${missing[*]}" >&2
        exit 1
    fi
fi
source "$here/scripts/setup.sh"
cd "$here"
# The static checks first (seconds each; a failure stops here): the import layers (import-linter; usdretime/
# holds viewer and devices as links, so they are checked too), ruff, and mypy on the core.
lint-imports --no-cache
ruff check
mypy
exec python -m pytest "$@"
