# Sourced by the scripts beside it: installs what the stack needs on Debian 12, once.
#   - Debian packages: Python's venv, the AVR toolchain and Arduino core, simavr, doctest, systemd
#   - a virtual environment in .venv with the stack installed (editable) and its dev tools
# Re-running is cheap: packages already present and an unchanged pyproject.toml are skipped.

APT_PACKAGES=(python3-venv python3-dev g++ make gcc-avr avr-libc arduino-core-avr simavr
              libsimavr-dev libelf-dev doctest-dev systemd)

ensure_debian_packages() {
    local missing=()
    for pkg in "${APT_PACKAGES[@]}"; do
        dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" \
            || missing+=("$pkg")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    local sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    echo "setup: installing Debian packages: ${missing[*]}" >&2
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
        "${missing[@]}" >&2
}

ensure_venv() {
    local python="${PYTHON:-python3}"
    if [ ! -x .venv/bin/python ]; then
        echo "setup: creating .venv with $($python --version)" >&2
        "$python" -m venv .venv
    fi
    local stamp=.venv/.ugv-installed
    local want
    want=$(sha256sum pyproject.toml | cut -d' ' -f1)
    if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
        echo "setup: installing the stack into .venv" >&2
        .venv/bin/python -m pip install -q --upgrade pip >&2
        .venv/bin/python -m pip install -q -e '.[dev]' >&2
        echo "$want" > "$stamp"
    fi
}

ensure_debian_packages
ensure_venv
