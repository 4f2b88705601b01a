# shellcheck shell=bash
# Bring-up and tear-down of the test environment ci/vcan-run promises to a command: SocketCAN
# interfaces vcan0 and vcan1 (UP), loopback UP and, optionally, a gpio-sim chip with 8 lines.
# Sourced by ci/vcan-run (host whose kernel has CAN) and by ci/lib/vcan-guest.sh (inside the VM).
# Functions return non-zero after setting VCANENV_ERROR to a one-line reason; they never exit.

# shellcheck disable=SC2034 # VCANENV_* are read by the scripts that source this file
VCANENV_IFACES=(vcan0 vcan1)
VCANENV_CREATED=()   # interfaces created here, deleted again by vcanenv_down
VCANENV_GPIOSIM_CFG="" # configfs dir of the gpio-sim chip created here, removed by vcanenv_down
VCANENV_ERROR=""
VCANENV_GPIOSIM_LINES=8

# vcanenv_up : create the missing interfaces of VCANENV_IFACES and set them all UP.
vcanenv_up() {
    local i out
    if ! ip link show dev "${VCANENV_IFACES[0]}" >/dev/null 2>&1 ||
        ! ip link show dev "${VCANENV_IFACES[1]}" >/dev/null 2>&1; then
        # vcan may be built in, a module, or absent; `ip link add` below is the real test.
        out="$(modprobe vcan 2>&1)" || true
    fi
    for i in "${VCANENV_IFACES[@]}"; do
        if ! ip link show dev "$i" >/dev/null 2>&1; then
            if ! out="$(ip link add dev "$i" type vcan 2>&1)"; then
                VCANENV_ERROR="cannot create $i: ${out//$'\n'/ }"
                return 1
            fi
            VCANENV_CREATED+=("$i")
        fi
        if ! out="$(ip link set dev "$i" up 2>&1)"; then
            VCANENV_ERROR="cannot set $i up: ${out//$'\n'/ }"
            return 1
        fi
    done
}

# vcanenv_gpiosim_up NAME [MODULE.ko] : create gpio-sim chip NAME with one bank of
# VCANENV_GPIOSIM_LINES lines and make it live. Loads configfs and gpio-sim first: the kernel's
# own gpio-sim if it has one, else MODULE.ko (built by ci/setup). Exports PANOHEAD_GPIOSIM_*.
vcanenv_gpiosim_up() {
    local name="$1" ko="${2:-}" out cfg dev chip n
    local root=/sys/kernel/config
    modprobe configfs >/dev/null 2>&1 || true
    if ! mountpoint -q "$root"; then
        if ! out="$(mount -t configfs configfs "$root" 2>&1)"; then
            VCANENV_ERROR="cannot mount configfs on $root: ${out//$'\n'/ }"
            return 1
        fi
    fi
    if [[ ! -d "$root/gpio-sim" ]]; then
        if ! modprobe gpio-sim >/dev/null 2>&1; then
            if [[ -z "$ko" || ! -f "$ko" ]]; then
                VCANENV_ERROR="kernel $(uname -r) has no gpio-sim and no module was built for it (ci/setup builds .cache/gpio-sim/<kver>/gpio-sim-mod.ko)"
                return 1
            fi
            if ! out="$(insmod "$ko" 2>&1)"; then
                VCANENV_ERROR="insmod $ko failed: ${out//$'\n'/ }"
                return 1
            fi
        fi
    fi
    [[ -d "$root/gpio-sim" ]] || {
        VCANENV_ERROR="gpio-sim loaded but $root/gpio-sim is missing"
        return 1
    }
    cfg="$root/gpio-sim/$name"
    if ! out="$( (mkdir "$cfg" && mkdir "$cfg/bank0" &&
        echo "$VCANENV_GPIOSIM_LINES" >"$cfg/bank0/num_lines" &&
        echo panohead-gpiosim >"$cfg/bank0/label" &&
        echo 1 >"$cfg/live") 2>&1)"; then
        VCANENV_ERROR="cannot create gpio-sim chip $cfg: ${out//$'\n'/ }"
        [[ -d "$cfg" ]] && VCANENV_GPIOSIM_CFG="$cfg"
        return 1
    fi
    VCANENV_GPIOSIM_CFG="$cfg"
    dev="$(<"$cfg/dev_name")"        # platform device, e.g. gpio-sim.0
    chip="$(<"$cfg/bank0/chip_name")" # e.g. gpiochip0
    # devtmpfs creates the node synchronously with the device; check rather than assume.
    [[ -c "/dev/$chip" ]] || {
        VCANENV_ERROR="gpio-sim chip is live but /dev/$chip does not exist"
        return 1
    }
    for ((n = 0; n < VCANENV_GPIOSIM_LINES; n++)); do
        [[ -w "/sys/devices/platform/$dev/$chip/sim_gpio$n/pull" ]] || {
            VCANENV_ERROR="missing /sys/devices/platform/$dev/$chip/sim_gpio$n/pull"
            return 1
        }
    done
    export PANOHEAD_GPIOSIM_CHIP="/dev/$chip"
    export PANOHEAD_GPIOSIM_DIR="/sys/devices/platform/$dev/$chip"
    export PANOHEAD_GPIOSIM_LABEL=panohead-gpiosim
    export PANOHEAD_GPIOSIM_LINES="$VCANENV_GPIOSIM_LINES"
}

# vcanenv_down : undo what vcanenv_up / vcanenv_gpiosim_up created (best effort, quiet).
vcanenv_down() {
    local i cfg="$VCANENV_GPIOSIM_CFG"
    if [[ -n "$cfg" && -d "$cfg" ]]; then
        echo 0 >"$cfg/live" 2>/dev/null || true
        rmdir "$cfg/bank0" 2>/dev/null || true
        rmdir "$cfg" 2>/dev/null || true
    fi
    VCANENV_GPIOSIM_CFG=""
    for i in "${VCANENV_CREATED[@]}"; do
        ip link delete dev "$i" 2>/dev/null || true
    done
    VCANENV_CREATED=()
}
