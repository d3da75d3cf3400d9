#!/usr/bin/env bash
# System packages the tests need (and the cross linkers of the package command), installed with apt-get when missing (idempotent, quiet).
#   libclang-dev: bindgen of the `fmi` dev-dependency (tests/rust_master.rs) loads libclang.so.
#   valgrind:     scripts/valgrind.sh.
#   gcc:          scripts/valgrind.sh compiles scripts/valgrind_loop.c.
#   gcc-mingw-w64-x86-64, gcc-aarch64-linux-gnu, libc6-dev-arm64-cross: the package command links
#                 the Windows and ARM binaries with them (it installs them itself when a test link
#                 fails, src/bin/package/toolchain.rs), and python_tests/test_foreign_binaries.py
#                 cross-compiles its C master;
#   wine64, qemu-user: that test runs the foreign binaries.
# Runs as root (CI, developer machines); with another user it tries sudo.
# `system-deps.sh --only libclang`: just the fmi crate's libclang (the main job's native master).
set -euo pipefail
need=()
if [ "${1:-}" = "--only" ] && [ "${2:-}" = "libclang" ]; then
    only_libclang=1
else
    only_libclang=0
fi
dpkg-query -W -f='${Status}' libclang-dev 2>/dev/null | grep -q "ok installed" || need+=(libclang-dev)
if [ "$only_libclang" -eq 0 ]; then
command -v valgrind >/dev/null 2>&1 || need+=(valgrind)
command -v gcc >/dev/null 2>&1 || need+=(gcc)
command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1 || need+=(gcc-mingw-w64-x86-64)
command -v aarch64-linux-gnu-gcc >/dev/null 2>&1 || need+=(gcc-aarch64-linux-gnu)
[ -f /usr/aarch64-linux-gnu/lib/crti.o ] || need+=(libc6-dev-arm64-cross)  # the include dir alone may be the kernel headers'
{ command -v wine64 >/dev/null 2>&1 || [ -x /usr/lib/wine/wine64 ]; } || need+=(wine64)
command -v qemu-aarch64 >/dev/null 2>&1 || need+=(qemu-user)
fi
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
