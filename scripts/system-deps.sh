#!/usr/bin/env bash
# System packages the tests need, installed with apt-get when missing (idempotent, quiet).
#   libclang-dev: bindgen of the `fmi` dev-dependency (tests/rust_master.rs) loads libclang.so.
#   valgrind:     scripts/valgrind.sh.
#   gcc:          scripts/valgrind.sh compiles scripts/valgrind_loop.c.
# Runs as root (CI, developer machines); with another user it tries sudo.
set -euo pipefail
need=()
dpkg-query -W -f='${Status}' libclang-dev 2>/dev/null | grep -q "ok installed" || need+=(libclang-dev)
command -v valgrind >/dev/null 2>&1 || need+=(valgrind)
command -v gcc >/dev/null 2>&1 || need+=(gcc)
if [ ${#need[@]} -gt 0 ]; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    echo "system-deps: installing ${need[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    log=$(mktemp)
    if ! { $sudo apt-get update -qq && $sudo apt-get install -y -qq --no-install-recommends "${need[@]}"; } >"$log" 2>&1; then
        cat "$log" >&2
        exit 1
    fi
    rm -f "$log"
fi
