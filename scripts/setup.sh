#!/usr/bin/env bash
# Set up a development/CI environment from the repository root; safe to run again.
#
# 1. .venv with python3 >= 3.11 (created only if missing), package installed editable with the
#    [test,plot] extras (re-installed only when pyproject.toml changed since the last run).
# 2. Rendering: a 16×16 scene is rendered; if that fails (no adapter, or only an OpenGL one,
#    which the package refuses), Mesa's lavapipe Vulkan CPU driver is installed
#    (apt-get install mesa-vulkan-drivers) and the render repeated. "ready" only after it works.
# 3. npm install, only if a package.json exists.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."

say() { printf 'setup: %s\n' "$*"; }
die() { printf 'setup: error: %s\n' "$*" >&2; exit 1; }

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"
    elif command -v sudo >/dev/null 2>&1; then sudo -n "$@"
    else return 1
    fi
}

apt_install() {  # apt_install REASON PACKAGE...
    local reason=$1; shift
    command -v apt-get >/dev/null 2>&1 ||
        die "$reason, and apt-get is not available: install $* with your package manager"
    say "installing $* ($reason)"
    as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq >/dev/null &&
        as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >/dev/null ||
        die "apt-get install $* failed (needs root or passwordless sudo)"
}

# --- Python ------------------------------------------------------------------------------------
PY=${PYTHON:-python3}
command -v "$PY" >/dev/null 2>&1 || die "$PY not found: install Python >= 3.11 (Debian 12: apt-get install python3 python3-venv)"
"$PY" -c 'import sys; sys.exit(sys.version_info < (3, 11))' ||
    die "$("$PY" -V 2>&1) is too old: Python >= 3.11 is required (set PYTHON=/path/to/python3.11)"

if [ ! -x .venv/bin/python ]; then
    if ! "$PY" -c 'import ensurepip, venv' >/dev/null 2>&1; then
        apt_install "python3 cannot create virtual environments (no ensurepip)" python3-venv
    fi
    say "creating .venv ($("$PY" -V 2>&1))"
    "$PY" -m venv .venv || die "python3 -m venv .venv failed"
fi

stamp=.venv/.marschner-setup-stamp
want=$(sha256sum pyproject.toml | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ] ||
        ! .venv/bin/python -c 'import marschner_wgpu' >/dev/null 2>&1; then
    say "installing marschner-wgpu (editable) with [test,plot] into .venv"
    # --no-compile: pip byte-compiles on one core; compileall below uses every core (on 2
    # cores the install took 21.6 s with pip's compile, 15.0 + 4.6 s this way).
    .venv/bin/python -m pip install -q --no-compile --disable-pip-version-check \
        -e '.[test,plot]' || die "pip install -e '.[test,plot]' failed (see the output above)"
    site=$(.venv/bin/python -c 'import sysconfig; print(sysconfig.get_path("purelib"))')
    .venv/bin/python -m compileall -q -j 0 "$site" >/dev/null || true
    printf '%s\n' "$want" >"$stamp"
fi
# Byte-compiled modules for every later process: where PYTHONDONTWRITEBYTECODE is set, each
# command would otherwise compile the package's modules from source (a fifth of a tiny
# render's start-up, issue 22). A module edited since is compiled in memory as usual.
.venv/bin/python -m compileall -q -j 0 marschner_wgpu >/dev/null || true

# --- wgpu adapter ------------------------------------------------------------------------------
# Mesa wants an existing XDG_RUNTIME_DIR (else it prints an error line); same folder as gpu.py.
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
    export XDG_RUNTIME_DIR="${TMPDIR:-/tmp}/marschner-wgpu-xdg-$(id -u)"
    mkdir -p -m 700 "$XDG_RUNTIME_DIR"
fi

probe() {  # renders a 16×16 scene; prints "device (type, backend)", or the reason on stderr
    .venv/bin/python - <<'EOF'
import sys

from marschner_wgpu.errors import MarschnerError

try:
    import numpy as np

    from marschner_wgpu import gpu
    from marschner_wgpu.render import Renderer

    scene = {"render": {"width": 16, "height": 16, "msaa": 1, "lut_size": 16},
             "hair": {"strands": 20, "segments": 4, "scalp": "sphere"},
             "head": {"enabled": False}}
    result = Renderer().render(scene)
    if not np.isfinite(result.hdr).all():
        raise MarschnerError("the test render produced non-finite pixels")
except MarschnerError as e:
    print(e, file=sys.stderr)
    sys.exit(1)
i = gpu.get_adapter().info
print(f"{i['device']} ({i['adapter_type']}, {i['backend_type']})")
EOF
}

# A Vulkan (or Metal/D3D12) adapter that renders: an OpenGL-only machine (Mesa's GL libraries,
# no Vulkan driver) has an adapter too, but the package refuses it, so "an adapter exists" is
# not the test; a tiny render is.
if adapter=$(probe 2>.venv/.probe-error); then
    say "rendering works on: $adapter"
else
    say "no adapter can render here: $(cat .venv/.probe-error)"
    apt_install "lavapipe (Mesa's Vulkan CPU driver) provides a Vulkan adapter" \
        mesa-vulkan-drivers
    if ! adapter=$(probe 2>.venv/.probe-error); then
        # A driver list in the environment hides the driver just installed from the Vulkan loader.
        icd=""
        for v in VK_ICD_FILENAMES VK_DRIVER_FILES; do
            [ -n "${!v:-}" ] && icd="$icd; $v=${!v} is set: the Vulkan loader reads only those files (unset it to let it find lavapipe)"
        done
        die "rendering still fails after installing mesa-vulkan-drivers: $(cat .venv/.probe-error)$icd (check 'vulkaninfo --summary', package vulkan-tools)"
    fi
    say "rendering works on: $adapter"
fi
rm -f .venv/.probe-error

# --- Node (later: WGSL validation with Dawn/Tint) ----------------------------------------------
if [ -f package.json ]; then
    command -v npm >/dev/null 2>&1 || die "package.json exists but npm is not installed (Debian 12: apt-get install nodejs npm)"
    say "npm install"
    npm install --no-audit --no-fund --loglevel=error >/dev/null || die "npm install failed"
fi

say "ready"
