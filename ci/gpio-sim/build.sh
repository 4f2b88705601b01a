#!/usr/bin/env bash
# ci/gpio-sim/build.sh KVER OUTDIR — build gpio-sim-mod.ko for kernel KVER into OUTDIR.
#
# Needs linux-headers-KVER and linux-source-6.1 (/usr/src/linux-source-6.1.tar.xz). Takes
# drivers/gpio/gpio-sim.c (+ its private header gpiolib.h) and kernel/irq/irq_sim.c from the
# source tarball, patches irq_sim.c to
# avoid irq_to_desc() (not exported to modules), and builds both into one module. The result
# appears atomically (built in a temp dir, then renamed), so an interrupted build leaves no
# half-written .ko behind. Called by ci/setup.
set -euo pipefail

die() {
    printf 'gpio-sim build: ERROR: %s\n' "$*" >&2
    exit 1
}
(($# == 2)) || die "usage: $0 KVER OUTDIR"
KVER="$1" OUTDIR="$2"
HERE="$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")"
KBUILD_DIR="/lib/modules/$KVER/build"
TARBALL="${PANOHEAD_LINUX_SOURCE_TARBALL:-/usr/src/linux-source-6.1.tar.xz}"

[[ -f "$KBUILD_DIR/Makefile" ]] || die "no kernel build tree at $KBUILD_DIR (install linux-headers-$KVER)"
[[ -f "$TARBALL" ]] || die "no $TARBALL (install linux-source-6.1)"

WORK="$(mktemp -d "${TMPDIR:-/tmp}/gpio-sim-build.XXXXXX")"
trap 'rm -rf "$WORK"' EXIT

# gpio-sim.c uses struct gpio_desc from gpiolib.h, so the source must be the kernel's own version.
img_ver="$(dpkg-query -W -f='${Version}' "linux-image-$KVER" 2>/dev/null || true)"
src_ver="$(dpkg-query -W -f='${Version}' linux-source-6.1 2>/dev/null || true)"
if [[ -n "$img_ver" && -n "$src_ver" && "$img_ver" != "$src_ver" ]]; then
    printf 'gpio-sim build: warning: linux-image-%s is %s but linux-source-6.1 is %s\n' \
        "$KVER" "$img_ver" "$src_ver" >&2
fi

# The tarball has one top-level folder (linux-source-6.1/); extract just the three files.
# --strip-components=3 drops "linux-source-6.1/drivers/gpio" and "linux-source-6.1/kernel/irq".
top="$(basename "$TARBALL" .tar.xz)"
tar -xJf "$TARBALL" -C "$WORK" --strip-components=3 \
    "$top/drivers/gpio/gpio-sim.c" "$top/drivers/gpio/gpiolib.h" "$top/kernel/irq/irq_sim.c" ||
    die "could not extract gpio-sim.c / gpiolib.h / irq_sim.c from $TARBALL"
for f in gpio-sim.c gpiolib.h irq_sim.c; do
    [[ -f "$WORK/$f" ]] || die "extraction produced no $f"
done

old='handle_simple_irq(irq_to_desc(irqnum))'
grep -qF "$old" "$WORK/irq_sim.c" ||
    die "irq_sim.c no longer contains '$old': review the patch in $0"
sed -i "s/handle_simple_irq(irq_to_desc(irqnum))/generic_handle_irq(irqnum)/" "$WORK/irq_sim.c"
cp "$HERE/Kbuild" "$WORK/Kbuild"

make -s -C "$KBUILD_DIR" M="$WORK" -j"$(nproc)" modules >"$WORK/build.log" 2>&1 || {
    cat "$WORK/build.log" >&2
    die "module build failed"
}
# modpost only warns about unresolved symbols; such a module would fail to load in the VM.
if grep -E 'WARNING: modpost: .*undefined' "$WORK/build.log" >&2; then
    die "module references symbols the kernel does not export"
fi
[[ -s "$WORK/gpio-sim-mod.ko" ]] || die "make succeeded but produced no gpio-sim-mod.ko"
vermagic="$(modinfo -F vermagic "$WORK/gpio-sim-mod.ko")"
[[ "$vermagic" == "$KVER "* ]] || die "module vermagic '$vermagic' does not match $KVER"

mkdir -p "$OUTDIR"
cp "$WORK/gpio-sim-mod.ko" "$OUTDIR/.gpio-sim-mod.ko.tmp"
mv -f "$OUTDIR/.gpio-sim-mod.ko.tmp" "$OUTDIR/gpio-sim-mod.ko"
printf 'gpio-sim build: %s (vermagic %s)\n' "$OUTDIR/gpio-sim-mod.ko" "$vermagic" >&2
