#!/usr/bin/env bash
# ci/lib/vcan-guest.sh IO_DIR — runs as root inside the virtme-ng VM started by ci/vcan-run.
#
# IO_DIR is a host directory shared read-write with the guest. It holds, from the host:
#   cmd      the command line to run (bash -c)
#   env      `export NAME=VALUE` lines: the caller's PATH, VIRTUAL_ENV, PANOHEAD_*, PYTEST*, CI*...
#   gpiosim  present when --gpio-sim was given; contains the module path
# and receives from here:
#   rc       the command's exit status (written last: its presence means the command ran)
#   timing   "<guest uptime at command start> <command duration>" in seconds
#   setup-error  one line, when the environment could not be brought up
# The command's stdout/stderr are the VM's (virtme-ng forwards them to the host's unchanged).
set -uo pipefail

io="$1"
here="$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")"
repo="$(cd "$here/../.." && pwd)"
export PATH="/usr/sbin:/usr/bin:/sbin:/bin:$PATH"

# shellcheck source=ci/lib/vcan-env.sh
source "$here/vcan-env.sh"

setup_fail() {
    printf '%s\n' "$*" >"$io/setup-error"
    printf 'vcan-run (guest): %s\n' "$*" >&2
    exit 2
}

ip link set dev lo up || setup_fail "cannot set lo up"
vcanenv_up || setup_fail "$VCANENV_ERROR"
if [[ -f "$io/gpiosim" ]]; then
    vcanenv_gpiosim_up chip0 "$(<"$io/gpiosim")" || setup_fail "$VCANENV_ERROR"
fi

# The guest sees the host's filesystem read-only, except /tmp, /var, /etc... (guest-only
# overlays) and the --rwdir folders. Point the usual per-user caches at /tmp.
export HOME=/tmp/vcan-run-home
mkdir -p "$HOME"
export HYPOTHESIS_STORAGE_DIRECTORY=/tmp/vcan-run-hypothesis
export PYTHONDONTWRITEBYTECODE=1
# shellcheck disable=SC1091
source "$io/env" || setup_fail "cannot read $io/env"
export PANOHEAD_VCAN_RUN=vm

cmd="$(<"$io/cmd")"
cd "$repo" || setup_fail "cannot cd to $repo"
read -r up _ </proc/uptime
t0="${EPOCHREALTIME/,/.}"
bash -c "$cmd" </dev/null
rc=$?
t1="${EPOCHREALTIME/,/.}"
awk -v u="$up" -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f %.2f\n", u, b - a }' >"$io/timing"
printf '%d\n' "$rc" >"$io/rc.tmp" && mv "$io/rc.tmp" "$io/rc"
exit "$rc"
