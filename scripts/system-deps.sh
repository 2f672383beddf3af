#!/usr/bin/env bash
# Installs the system libraries shadergrade renders with (Mesa's EGL and OSMesa) when they are missing,
# and Debian's chromium, which the batch report's browser test drives through Playwright.
set -euo pipefail
need=()
have_lib() { ldconfig -p 2>/dev/null | grep -q "$1"; }
have_lib 'libEGL.so.1 '    || need+=(libegl1)
have_lib 'libEGL_mesa.so.0' || need+=(libegl-mesa0)
have_lib 'libGL.so.1 '     || need+=(libgl1)
[ -e /usr/lib/x86_64-linux-gnu/dri/swrast_dri.so ] || [ -e /usr/lib/aarch64-linux-gnu/dri/swrast_dri.so ] || need+=(libgl1-mesa-dri)
# OSMesa is optional (gone from Mesa 25.1 on): install it where the distribution still has it.
if ! have_lib 'libOSMesa.so'; then
    if apt-cache show libosmesa6 >/dev/null 2>&1; then need+=(libosmesa6); fi
fi
# The browser test skips with a reason without it; SHADERGRADE_NO_BROWSER=1 leaves it out (Gradescope's
# image, a server).
if [ -z "${SHADERGRADE_NO_BROWSER:-}" ] && [ ! -x /usr/bin/chromium ]; then
    if apt-cache show chromium >/dev/null 2>&1; then need+=(chromium); fi
fi
# npm installs axe-core, the browser tests' accessibility scan (make setup runs `npm ci`).
if [ -z "${SHADERGRADE_NO_BROWSER:-}" ] && ! command -v npm >/dev/null 2>&1; then
    if apt-cache show npm >/dev/null 2>&1; then need+=(nodejs npm); fi
fi
if [ ${#need[@]} -eq 0 ]; then exit 0; fi
echo "shadergrade: installing system packages: ${need[*]}"
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq || true
$sudo apt-get install -y -qq --no-install-recommends "${need[@]}"
