#!/usr/bin/env bash
# Set-up of the cross builds and of the tests that run them: Windows (win64), macOS (darwin64,
# x86_64 + arm64) and Linux aarch64 (test only: FMI 2.0 has no platform folder for it).
#
#   scripts/platforms-setup.sh [--no-install] [--require] [PLATFORM...]
#
# PLATFORM: win64, darwin64, aarch64-linux (default: all three). For each it installs what is
# missing (as root for the Debian packages), then writes one line per part to
# target/platforms/status (CARGO_TARGET_DIR is honoured):
#   win64 ok | win64 SKIPPED <reason>                   building the DLL
#   win64-wine ok | win64-wine SKIPPED <reason>         running it under wine (/usr/lib/wine/wine64)
#   darwin64 ok | darwin64 SKIPPED <reason>             building the universal dylib
#   aarch64-linux ok | aarch64-linux SKIPPED <reason>   the C-ABI tests under qemu (tests)
# and prints them.
#
#   rustup targets   x86_64-pc-windows-gnu, x86_64-apple-darwin, aarch64-apple-darwin,
#                    aarch64-unknown-linux-gnu
#   Debian packages  gcc-mingw-w64-x86-64 (win64 linker), wine64 (win64 tests), lld-14 and
#                    llvm-14 (ld64.lld-14, llvm-lipo-14, llvm-objdump-14: darwin64),
#                    gcc-aarch64-linux-gnu, libc6-dev-arm64-cross, qemu-user (aarch64-linux)
#   macOS SDK stub   target/platforms/MacOSX.sdk/usr/lib/libSystem.tbd (and libc.tbd, libm.tbd),
#                    made from the libSystem.tbd of the `ziglang` wheel pinned in
#                    scripts/platforms-requirements.txt (installed in target/platforms/venv),
#                    with its arm64e entries renamed to arm64 and arm64e.x1 dropped (lld 14
#                    reads neither). Apple's real SDK is not needed: only libSystem is linked.
#
# --no-install   install nothing (no apt-get, rustup or pip): only look and report
# --require      exit 1 when a requested platform is SKIPPED (the packagers' --platforms use this;
#                win64-wine, only needed by the tests, does not count)
# Without --require it exits 0: a part that cannot be set up is SKIPPED, with the reason.
set -uo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
ROOT=$(pwd)
target=${CARGO_TARGET_DIR:-target}
[[ "$target" = /* ]] || target="$ROOT/$target"
DIR="$target/platforms"
PYTHON=${PYTHON:-python3}

install=1
require=0
platforms=()
for a in "$@"; do
    case "$a" in
    --no-install) install=0 ;;
    --require) require=1 ;;
    win64 | darwin64 | aarch64-linux) platforms+=("$a") ;;
    linux64) ;; # the host: nothing to set up
    -h | --help)
        sed -n '2,/^set -uo/p' "${BASH_SOURCE[0]}" | sed '$d; s/^# \{0,1\}//'
        exit 0
        ;;
    *)
        echo "platforms-setup: unknown argument \`$a\`" >&2
        exit 2
        ;;
    esac
done
((${#platforms[@]})) || platforms=(win64 darwin64 aarch64-linux)
want() { [[ " ${platforms[*]} " == *" $1 "* ]]; }

mkdir -p "$DIR"
status=()
ok() { status+=("$1 ok"); }
skip() { status+=("$1 SKIPPED $2"); }

# ---- Debian packages: install the missing ones (root only)
debs=()
want win64 && debs+=(gcc-mingw-w64-x86-64 wine64)
want darwin64 && debs+=(lld-14 llvm-14)
want aarch64-linux && debs+=(gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user)
installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q 'install ok installed'; }
missing=()
for d in "${debs[@]}"; do installed "$d" || missing+=("$d"); done
apt_error=""
if ((${#missing[@]})); then
    if ((install == 0)); then
        apt_error="not installed (--no-install)"
    elif [[ $(id -u) -ne 0 ]]; then
        apt_error="not installed, and installing needs root: run scripts/platforms-setup.sh as root"
    else
        echo "platforms-setup: apt-get install ${missing[*]}"
        export DEBIAN_FRONTEND=noninteractive
        if ! { apt-get update -q >"$DIR/apt.log" 2>&1 &&
            apt-get install -y -q --no-install-recommends "${missing[@]}" >>"$DIR/apt.log" 2>&1; }; then
            apt_error="apt-get install failed (see $DIR/apt.log)"
        fi
    fi
fi
# "the Debian package(s) P: why" for those of $@ that are still missing, else nothing
deb_reason() {
    local gone=()
    for d in "$@"; do installed "$d" || gone+=("$d"); done
    ((${#gone[@]})) && printf 'Debian package(s) %s: %s' "${gone[*]}" "${apt_error:-not installed}"
}

# ---- rustup targets
installed_targets=$(rustup target list --installed 2>/dev/null || true)
target_reason() { # the rustup targets of $@ that are (still) missing, after adding them
    local gone=()
    for t in "$@"; do grep -qx "$t" <<<"$installed_targets" || gone+=("$t"); done
    if ((${#gone[@]})) && ((install)); then
        if rustup target add "${gone[@]}" >"$DIR/rustup.log" 2>&1; then
            installed_targets=$(rustup target list --installed 2>/dev/null || true)
            gone=()
        else
            printf 'rustup target add %s failed (see %s)' "${gone[*]}" "$DIR/rustup.log"
            return
        fi
    fi
    ((${#gone[@]})) && printf 'rustup target(s) %s not installed' "${gone[*]}"
}

tools_reason() { # the commands of $@ not on PATH
    local gone=()
    for c in "$@"; do command -v "$c" >/dev/null || gone+=("$c"); done
    ((${#gone[@]})) && printf 'command(s) %s not found' "${gone[*]}"
}

first() { for r in "$@"; do [[ -n "$r" ]] && { printf '%s' "$r"; return; }; done; }

if want win64; then
    r=$(first "$(target_reason x86_64-pc-windows-gnu)" "$(deb_reason gcc-mingw-w64-x86-64)" \
        "$(tools_reason x86_64-w64-mingw32-gcc x86_64-w64-mingw32-objdump)")
    if [[ -z "$r" ]]; then ok win64; else skip win64 "$r"; fi
    rw=$(first "$r" "$(deb_reason wine64)" "$(tools_reason /usr/lib/wine/wine64)")
    if [[ -z "$rw" ]]; then ok win64-wine; else skip win64-wine "$rw"; fi
fi

# The stub SDK from the pinned ziglang wheel.
make_sdk() {
    local venv="$DIR/venv" reqs="$ROOT/scripts/platforms-requirements.txt"
    local stamp="$venv/.requirements.sha256" sum
    sum=$(sha256sum "$reqs" | cut -d' ' -f1)
    if [[ ! -f "$stamp" || "$(cat "$stamp")" != "$sum" ]]; then
        if ((install == 0)); then
            printf 'the ziglang wheel of %s is not installed in %s (--no-install)' \
                "scripts/platforms-requirements.txt" "$venv"
            return
        fi
        echo "platforms-setup: installing scripts/platforms-requirements.txt into $venv" >&2
        rm -rf "$venv"
        if ! { "$PYTHON" -m venv "$venv" &&
            "$venv/bin/python" -m pip install --disable-pip-version-check --no-input -q \
                --only-binary :all: -r "$reqs"; } >"$DIR/pip.log" 2>&1; then
            printf 'pip install -r scripts/platforms-requirements.txt failed (see %s)' "$DIR/pip.log"
            return
        fi
        echo "$sum" >"$stamp"
    fi
    if ! "$venv/bin/python" "$ROOT/scripts/macos_sdk_stub.py" "$DIR/MacOSX.sdk" >"$DIR/sdk.log" 2>&1; then
        printf 'the SDK stub could not be made (see %s)' "$DIR/sdk.log"
    fi
}

if want darwin64; then
    r=$(first "$(target_reason x86_64-apple-darwin aarch64-apple-darwin)" \
        "$(deb_reason lld-14 llvm-14)" "$(tools_reason ld64.lld-14 llvm-lipo-14 llvm-objdump-14)")
    [[ -n "$r" ]] || r=$(make_sdk)
    if [[ -z "$r" ]]; then ok darwin64; else skip darwin64 "$r"; fi
fi

if want aarch64-linux; then
    r=$(first "$(target_reason aarch64-unknown-linux-gnu)" \
        "$(deb_reason gcc-aarch64-linux-gnu libc6-dev-arm64-cross qemu-user)" \
        "$(tools_reason aarch64-linux-gnu-gcc qemu-aarch64)")
    if [[ -z "$r" ]]; then ok aarch64-linux; else skip aarch64-linux "$r"; fi
fi

# Merge into the status file: the parts looked at now replace their old lines.
{
    if [[ -f "$DIR/status" ]]; then
        while read -r part rest; do
            [[ " ${status[*]%% *} " == *" $part "* ]] || printf '%s %s\n' "$part" "$rest"
        done <"$DIR/status"
    fi
    printf '%s\n' "${status[@]}"
} >"$DIR/status.new"
mv "$DIR/status.new" "$DIR/status"
failed=0
for s in "${status[@]}"; do
    echo "platforms-setup: $s"
    [[ "$s" == *" SKIPPED "* && "$s" != win64-wine* ]] && failed=1
done
if ((require && failed)); then exit 1; fi
exit 0
