# shellcheck shell=bash
# Shared helpers for ci/setup and ci/vcan-run. Source it; it defines functions only
# (plus PANOHEAD_REPO), it does not change shell options.

# Repository root, resolved from this file's location (works from any cwd and through symlinks).
PANOHEAD_REPO="$(cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/../.." && pwd)"

# ci_log PREFIX MESSAGE... : one line on stderr.
ci_log() {
    local prefix="$1"
    shift
    printf '%s: %s\n' "$prefix" "$*" >&2
}

# ci_now : seconds since the epoch with milliseconds (EPOCHREALTIME is a bash 5 builtin).
ci_now() {
    local t="${EPOCHREALTIME/,/.}"
    printf '%.3f' "$t"
}

# ci_elapsed START : seconds (one decimal) since START (a ci_now value).
ci_elapsed() {
    awk -v a="$1" -v b="$(ci_now)" 'BEGIN { printf "%.1f", b - a }'
}

# ci_vm_kernel_version : version of the newest Debian 6.1 kernel image in /boot, e.g.
# "6.1.0-58-amd64". PANOHEAD_VM_KERNEL=/boot/vmlinuz-X overrides the choice. Prints nothing and
# returns 1 when there is none.
ci_vm_kernel_version() {
    local img
    if [[ -n "${PANOHEAD_VM_KERNEL:-}" ]]; then
        img="$PANOHEAD_VM_KERNEL"
        [[ -e "$img" ]] || return 1
    else
        img="$(compgen -G '/boot/vmlinuz-6.1*' | sort -V | tail -n 1)" || true
        [[ -n "$img" ]] || return 1
    fi
    printf '%s\n' "${img#*/vmlinuz-}"
}

# ci_gpiosim_module KVER : path of the cached gpio-sim module for that kernel (may not exist).
ci_gpiosim_module() {
    printf '%s/.cache/gpio-sim/%s/gpio-sim-mod.ko\n' "$PANOHEAD_REPO" "$1"
}
