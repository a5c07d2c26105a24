#!/usr/bin/env bash
# Try usdretime on the built-in bouncing ball (or the shot given first): the viewer where there is a display, the headless
# demo otherwise. Extra arguments go to the command.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
source "$here/scripts/setup.sh"
if [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ] && usdretime view --help >/dev/null 2>&1; then
    if [ "$#" -eq 0 ] || [ "${1#-}" != "$1" ]; then
        set -- ball "$@"  # no shot named: the ball (a bare 'usdretime view' opens the chooser instead)
    fi
    exec usdretime view "$@"
fi
exec usdretime demo "$@"
