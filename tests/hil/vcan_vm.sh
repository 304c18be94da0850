#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# vcan_vm.sh -- run a HIL guest script on virtual CAN (vcan0) inside a throwaway qemu VM.
#
# For hosts whose kernel has no CAN support: boots Debian's own amd64 kernel under qemu (TCG
# software emulation, no KVM needed), loads can, can-raw, can-dev and vcan, creates vcan0 and
# runs a guest script next to the test's static binaries. Result files come back to the host.
# Nothing is installed on the host: Debian packages are fetched with `apt-get download` into a
# cache directory and unpacked there with dpkg-deb; a second run downloads nothing.
#
# Usage:
#   vcan_vm.sh --guest-script FILE [--bin FILE]... [--data FILE]... [--arg ARG]... [--env K=V]...
#              [--out DIR] [--cache DIR] [--timeout S] [--realtime] [--icount-shift N]
#              [--cpu MODEL] [--memory MIB] [--module NAME]... [--verbose] [--keep-work]
#   vcan_vm.sh --cache DIR --prepare      (fetch and unpack only, e.g. to warm a CI cache)
#
#   --guest-script FILE  POSIX sh script run in the guest (see "Guest-script interface").
#   --bin FILE           static executable to put on the guest's PATH (repeatable). It runs on
#                        qemu's CPU model (-cpu max: up to AVX2, no AVX-512): build it without
#                        -march=native.
#   --data FILE          extra input file, available as $HIL_DATA/<basename> (repeatable).
#   --arg ARG            positional argument for the guest script (repeatable, in order).
#   --env K=V            environment variable exported to the guest script (repeatable).
#   --out DIR            result directory (default ./hil-out). Must be empty, absent, or a
#                        previous result directory (marker file .hil-out): it is cleared first.
#   --cache DIR          package cache (default $SSLBPINN_HIL_CACHE, else ./hil-cache).
#   --timeout S          host wall-clock limit for the VM run, boot included (default 300).
#   --realtime           real-time emulation instead of the default deterministic virtual time
#                        (-icount shift=N,sleep=off: the guest clock counts instructions, 2^N ns
#                        each; timing is reproducible but latencies are not real time).
#   --icount-shift N     default 3.
#   --cpu MODEL          qemu -cpu (default max).     --memory MIB   guest RAM (default 512).
#   --module NAME        extra kernel module from the Debian kernel (e.g. can-gw, can-bcm);
#                        its dependencies are added automatically.
#   --verbose            stream the guest console to stderr while it runs.
#   --keep-work          keep the per-run work files (initramfs, raw result stream) in OUT.
#
# Guest-script interface (the same script also runs natively through run_hil.sh):
#   * Run as `sh GUEST_SCRIPT ARG...` (busybox ash in the VM, /bin/sh natively: write POSIX sh)
#     with the working directory set to a scratch directory, as root in the VM.
#   * vcan interface $HIL_IFACE exists and is up (vcan0 in the VM; natively possibly another
#     name, so never hard-code it). $HIL_IFACE2, a second one for the multi-bus tests (vcan1 in
#     the VM; natively $SSLBPINN_HIL_IFACE2 or vcan1, empty when there is none).
#   * $HIL_BIN   directory holding the --bin executables under their basenames; first on PATH.
#   * $HIL_DATA  directory holding the --data files under their basenames.
#   * $HIL_OUT   write result files here; its whole content is copied back to --out.
#                guest.log (the script's stdout+stderr) and vm-* are reserved names.
#   * $HIL_MODE  vm-icount | vm-realtime | native: tighten timing assertions only in vm-icount.
#   * $HIL_LIB   sh helpers (hil_guest_lib.sh) to source: hil_candump_start FILE [--errors] [candump args]
#                / hil_candump_stop (a candump -L recording that listens before the start call
#                returns and has drained its socket before the stop call kills it),
#                hil_receivers IFACE / hil_wait_receivers IFACE N [TIMEOUT_S] (count of CAN
#                socket filters bound on IFACE: wait for a background process's sockets),
#                hil_log MSG.
#   * Tools: busybox applets and can-utils (candump, cansend, cangen, canplayer, canbusload,
#     cansequence, cangw) in the VM; natively the host's can-utils.
#   * The script's exit status is the run's verdict: 0 = pass. Background processes it started
#     must be stopped before it exits (the VM powers off right after).
#   * VM facts: one vCPU (a SCHED_FIFO busy loop starves everything else); $HIL_OUT is in RAM
#     (--memory); in vm-icount mode the guest clocks (CLOCK_REALTIME too, which starts at the
#     host's time) run in virtual time and idle time costs no real time, so `sleep 10` is
#     nearly free and guest-side timeouts are virtual. --timeout bounds the real time.
#   * Reserved names in $HIL_OUT: guest.log, .hil-out, vm-*, native-*.
#   Example, a controller against a simulated arm as two static processes:
#       . "$HIL_LIB"
#       n=$(hil_receivers "$HIL_IFACE")
#       sslbpinn-plant --bus "can:$HIL_IFACE" --lockstep >"$HIL_OUT/plant.log" 2>&1 &
#       plant=$!
#       hil_wait_receivers "$HIL_IFACE" $((n + 1)) 30     # the plant's socket is bound
#       hil_candump_start "$HIL_OUT/candump.log"
#       rc=0
#       CONTROLLER --bus "can:$HIL_IFACE" ... >"$HIL_OUT/controller.log" 2>&1 || rc=$?
#       hil_candump_stop
#       kill "$plant"; wait "$plant" || true
#       exit "$rc"
#   registered in tests/hil/CMakeLists.txt with
#       sslbpinn_add_hil_test(tracking GUEST_SCRIPT tracking.sh BINS sslbpinn-plant CONTROLLER
#                             CHECK tracking_check --log candump.log ...)
#   where the checker (e.g. using candump_log.hpp) asserts reply counts and tracking RMS.

# Result transfer: the guest packs $HIL_OUT as tar.gz, base64-encodes it between marker lines
# on a second serial port (ttyS1, a file on the host) with its size, md5 and the script's exit
# status; the host checks size and md5 before unpacking. The console (ttyS0) is saved as
# OUT/vm-console.log, phase timings as OUT/vm-timings.txt.
#
# Exit status: 0 guest script passed; 1 guest script failed; 2 usage error; 3 host-side setup
# failure (packages, unpacking, initramfs); 4 VM failure (boot, missing results, timeout).
#
# Needs on the host: bash >= 5, apt-get/apt-cache/dpkg-deb (Debian or derivative, amd64),
# xz, ldd, flock, timeout, md5sum, base64. apt-get update runs only when the package lists
# cannot resolve or fetch a package (it needs root); a warm cache works offline.
set -euo pipefail

PROG=vcan_vm.sh
SELF=$(readlink -f "${BASH_SOURCE[0]}")
GUEST_LIB=$(dirname "$SELF")/hil_guest_lib.sh   # becomes $HIL_LIB in the guest

usage() { sed -n '/^# Usage:/,/^# Guest-script interface/p' "$SELF" | sed '$d; s/^# \{0,1\}//'; }
die()  { local code=$1; shift; echo "$PROG: error: $*" >&2; exit "$code"; }
info() { echo "$PROG: $*" >&2; }

us_now() { echo "${EPOCHREALTIME/./}"; }
fmt_s()  { printf '%d.%03d' $(( $1 / 1000000 )) $(( ($1 % 1000000) / 1000 )); }

# ------------------------------------------------------------------------------- arguments
GUEST_SCRIPT="" OUT=./hil-out CACHE=${SSLBPINN_HIL_CACHE:-./hil-cache} TIMEOUT=300
REALTIME=0 ICOUNT_SHIFT=3 CPU=max MEMORY=512 VERBOSE=0 KEEP_WORK=0 PREPARE_ONLY=0
BINS=() DATAS=() GARGS=() GENVS=() EXTRA_MODULES=()
need_val() { [ $# -ge 2 ] || die 2 "option $1 needs a value (see --help)"; }
while [ $# -gt 0 ]; do
  case $1 in
    --guest-script) need_val "$@"; GUEST_SCRIPT=$2; shift 2 ;;
    --bin)          need_val "$@"; BINS+=("$2"); shift 2 ;;
    --data)         need_val "$@"; DATAS+=("$2"); shift 2 ;;
    --arg)          need_val "$@"; GARGS+=("$2"); shift 2 ;;
    --env)          need_val "$@"; GENVS+=("$2"); shift 2 ;;
    --out)          need_val "$@"; OUT=$2; shift 2 ;;
    --cache)        need_val "$@"; CACHE=$2; shift 2 ;;
    --timeout)      need_val "$@"; TIMEOUT=$2; shift 2 ;;
    --icount-shift) need_val "$@"; ICOUNT_SHIFT=$2; shift 2 ;;
    --cpu)          need_val "$@"; CPU=$2; shift 2 ;;
    --memory)       need_val "$@"; MEMORY=$2; shift 2 ;;
    --module)       need_val "$@"; EXTRA_MODULES+=("$2"); shift 2 ;;
    --realtime)     REALTIME=1; shift ;;
    --verbose)      VERBOSE=1; shift ;;
    --keep-work)    KEEP_WORK=1; shift ;;
    --prepare)      PREPARE_ONLY=1; shift ;;
    -h|--help)      usage; exit 0 ;;
    *)              die 2 "unknown argument '$1' (see --help)" ;;
  esac
done
[[ $TIMEOUT =~ ^[0-9]+$ ]] && [ "$TIMEOUT" -gt 0 ] || die 2 "--timeout must be a positive integer"
[[ $ICOUNT_SHIFT =~ ^[0-9]+$ ]] || die 2 "--icount-shift must be an integer"
[[ $MEMORY =~ ^[0-9]+$ ]] || die 2 "--memory must be an integer (MiB)"
if [ "$PREPARE_ONLY" = 0 ]; then
  [ -n "$GUEST_SCRIPT" ] || die 2 "--guest-script is required (see --help)"
  [ -f "$GUEST_SCRIPT" ] || die 2 "guest script '$GUEST_SCRIPT' not found"
  for f in "${BINS[@]}"; do
    [ -f "$f" ] && [ -x "$f" ] || die 2 "--bin '$f' is not an executable file"
    # A dynamically linked binary would not find its libraries in the guest.
    # (No `| grep -q` under pipefail: an early grep exit can fail the pipeline with 141.)
    if [[ $(LC_ALL=C readelf -l "$f" 2>/dev/null || true) == *"Requesting program interpreter"* ]]; then
      die 2 "--bin '$f' is dynamically linked; the guest needs static executables (-static)"
    fi
  done
  for f in "${DATAS[@]}"; do [ -f "$f" ] || die 2 "--data '$f' not found"; done
  for e in "${GENVS[@]}"; do
    [[ $e =~ ^[A-Za-z_][A-Za-z0-9_]*= ]] || die 2 "--env '$e' is not NAME=VALUE"
  done
fi
[ -f "$GUEST_LIB" ] || die 3 "$GUEST_LIB missing (it ships next to $PROG)"
for tool in apt-get apt-cache dpkg-deb xz ldd flock timeout md5sum base64 readelf; do
  command -v "$tool" >/dev/null || die 3 "'$tool' not found on the host"
done
[ "$(dpkg --print-architecture)" = amd64 ] || die 3 "only amd64 hosts are supported (Debian amd64 kernel and qemu)"

T0=$(us_now)
declare -A PHASE_US=()
phase_add() { PHASE_US[$1]=$(( ${PHASE_US[$1]:-0} + $2 )); }

mkdir -p "$CACHE" || die 3 "cannot create cache directory '$CACHE'"
CACHE=$(cd "$CACHE" && pwd)
mkdir -p "$CACHE"/{debs,tree,logs}

# All cache updates happen under this lock (parallel ctest runs share one cache).
exec 9>"$CACHE/.lock"
flock 9

# ------------------------------------------------------------------------------- packages
APT_OPTS=(-q)
[ "$(id -u)" = 0 ] && APT_OPTS+=(-o APT::Sandbox::User=root)  # no "_apt cannot access" warning
APT_UPDATED=0
apt_update_once() {
  [ "$APT_UPDATED" = 0 ] || return 1
  APT_UPDATED=1
  [ "$(id -u)" = 0 ] || { info "apt-get update needs root; skipping it"; return 1; }
  info "running apt-get update"
  apt-get "${APT_OPTS[@]}" update >"$CACHE/logs/apt-update.log" 2>&1 \
    || { cat "$CACHE/logs/apt-update.log" >&2; die 3 "apt-get update failed"; }
  apt_state
}

# Resolve the package set: the default kernel of the running Debian release (the package that
# linux-image-amd64 depends on), busybox-static, can-utils, and qemu-system-x86 with whatever it
# needs that the host lacks, plus its firmware packages. Sets DEBS (file names) and PKGSPECS
# (name=version). Returns 1 when the package lists cannot answer.
resolve_packages() {
  local kpkg qpkgs info
  kpkg=$(apt-cache depends linux-image-amd64 2>/dev/null \
         | awk '/Depends: linux-image-[0-9]/ {print $2; exit}') || true
  [ -n "$kpkg" ] || return 1
  qpkgs=$(apt-get -s --no-install-recommends install qemu-system-x86 2>/dev/null \
          | awk '/^Inst / {print $2}') || return 1
  # shellcheck disable=SC2086
  info=$(apt-cache show --no-all-versions "$kpkg" busybox-static can-utils \
         $qpkgs qemu-system-x86 qemu-system-common qemu-system-data seabios ipxe-qemu 2>/dev/null \
         | awk -F': ' '/^Package:/ {p=$2} /^Version:/ {v=$2} /^Architecture:/ {a=$2}
                       /^$/ {if (p != "") print p, v, a; p=""} END {if (p != "") print p, v, a}' \
         | sort -u) || return 1
  [ -n "$info" ] || return 1
  DEBS=() PKGSPECS=()
  local p v a
  while read -r p v a; do
    DEBS+=("${p}_${v/:/%3a}_${a}.deb")
    PKGSPECS+=("$p=$v")
  done <<<"$info"
  KERNEL_DEB=$(printf '%s\n' "${DEBS[@]}" | grep "^${kpkg}_") || return 1
  return 0
}

t=$(us_now)
MANIFEST=$CACHE/manifest.txt
# Resolving costs a few seconds of apt: reuse the last result while the package lists and the
# host's installed set (which decides the qemu libraries to fetch) are unchanged.
eval "$(apt-config shell APT_LISTS Dir::State::lists/d APT_STATUS Dir::State::status/f)"
apt_state() {
  APT_STATE=$( { stat -c '%n %s %Y' "${APT_LISTS:-/var/lib/apt/lists}"/*Packages* \
                   "${APT_STATUS:-/var/lib/dpkg/status}" 2>/dev/null || true; } | md5sum | cut -c1-16)
}
apt_state
use_manifest() {
  mapfile -t DEBS < <(awk '!/^#/ {print $1}' "$MANIFEST")
  mapfile -t PKGSPECS < <(awk '!/^#/ {print $2}' "$MANIFEST")
  KERNEL_DEB=$(awk '$3 == "kernel" {print $1}' "$MANIFEST")
  [ ${#DEBS[@]} -gt 0 ] && [ -n "$KERNEL_DEB" ]
}
missing_debs() {
  MISSING=()
  local i
  for i in "${!DEBS[@]}"; do
    [ -s "$CACHE/debs/${DEBS[$i]}" ] || MISSING+=("${PKGSPECS[$i]}")
  done
}
all_cached() { missing_debs; [ ${#MISSING[@]} -eq 0 ]; }
# Order: unchanged apt state -> cached result; else ask apt; else (offline, no lists) a
# complete cached set; only then apt-get update.
if [ -s "$MANIFEST" ] && [ "$(sed -n 1p "$MANIFEST")" = "# apt-state $APT_STATE" ] && use_manifest; then
  :
elif resolve_packages; then
  :
elif [ -s "$MANIFEST" ] && use_manifest && all_cached; then
  info "apt cannot resolve the package set; using the complete cached set from $MANIFEST"
elif apt_update_once && resolve_packages; then
  :
else
  die 3 "cannot resolve linux-image-amd64 / qemu-system-x86 with apt (no package lists? run apt-get update as root)"
fi
download_missing() {
  local dl=$CACHE/debs/.partial
  rm -rf "$dl" && mkdir -p "$dl"
  info "downloading ${#MISSING[@]} package(s): ${MISSING[*]}"
  if (cd "$dl" && apt-get "${APT_OPTS[@]}" download "${MISSING[@]}") >"$CACHE/logs/download.log" 2>&1; then
    mv "$dl"/*.deb "$CACHE/debs/"
    rmdir "$dl"
    return 0
  fi
  return 1
}
missing_debs
if [ ${#MISSING[@]} -gt 0 ]; then
  if ! download_missing; then
    # Stale package lists (a version vanished from the archive): refresh once and retry.
    apt_update_once || { cat "$CACHE/logs/download.log" >&2; die 3 "apt-get download failed"; }
    resolve_packages || die 3 "cannot resolve the package set after apt-get update"
    missing_debs
    download_missing || { cat "$CACHE/logs/download.log" >&2; die 3 "apt-get download failed"; }
  fi
  missing_debs
  [ ${#MISSING[@]} -eq 0 ] || die 3 "apt-get download did not produce: ${MISSING[*]}"
fi
{
  echo "# apt-state $APT_STATE"
  for i in "${!DEBS[@]}"; do
    kind=pkg; [ "${DEBS[$i]}" = "$KERNEL_DEB" ] && kind=kernel
    echo "${DEBS[$i]} ${PKGSPECS[$i]} $kind"
  done
} >"$MANIFEST.tmp" && mv "$MANIFEST.tmp" "$MANIFEST"
phase_add download $(( $(us_now) - t ))

deb_of() { printf '%s\n' "${DEBS[@]}" | grep "^$1_" || die 3 "package $1 is not in the resolved set"; }
stem() { basename "$1" .deb; }

# ------------------------------------------------------------------------------- unpack
# Each tree is unpacked into a temporary directory and renamed when complete, so an
# interrupted run never leaves a half-unpacked tree behind.
t=$(us_now)
unpack_tree() {  # unpack_tree NAME DEB... -> prints the tree path
  local name=$1 d; shift
  local key; key=$(printf '%s\n' "$@" | sort | md5sum | cut -c1-12)
  local dir=$CACHE/tree/$name-$key
  if [ ! -e "$dir/.complete" ]; then
    rm -rf "$dir" "$dir.tmp"; mkdir -p "$dir.tmp"
    for d in "$@"; do dpkg-deb -x "$CACHE/debs/$d" "$dir.tmp" || die 3 "dpkg-deb -x $d failed"; done
    printf '%s\n' "$@" >"$dir.tmp/.complete"
    mv "$dir.tmp" "$dir"
  fi
  echo "$dir"
}
mapfile -t QEMU_DEBS < <(printf '%s\n' "${DEBS[@]}" | grep -v -e "^$(stem "$KERNEL_DEB")" \
                          -e '^busybox-static_' -e '^can-utils_')
BUSYBOX_DIR=$(unpack_tree busybox "$(deb_of busybox-static)")
CANUTILS_DIR=$(unpack_tree can-utils "$(deb_of can-utils)")
QEMU_DIR=$(unpack_tree qemu "${QEMU_DEBS[@]}")

# Kernel: only the image, its config and the CAN modules are needed from the 70 MB package.
KERNEL_DIR=$CACHE/tree/kernel-$(stem "$KERNEL_DEB")
if [ ! -e "$KERNEL_DIR/.complete" ]; then
  rm -rf "$KERNEL_DIR" "$KERNEL_DIR.tmp"; mkdir -p "$KERNEL_DIR.tmp"
  dpkg-deb --fsys-tarfile "$CACHE/debs/$KERNEL_DEB" | tar -x -C "$KERNEL_DIR.tmp" --wildcards \
    './boot/vmlinuz-*' './boot/config-*' './lib/modules/*/kernel/net/can/*' \
    './lib/modules/*/kernel/drivers/net/can/*' || die 3 "unpacking $KERNEL_DEB failed"
  echo "$KERNEL_DEB" >"$KERNEL_DIR.tmp/.complete"
  mv "$KERNEL_DIR.tmp" "$KERNEL_DIR"
fi
phase_add extract $(( $(us_now) - t ))

# ------------------------------------------------------------------------------- kernel image
t=$(us_now)
KCONFIG=$(echo "$KERNEL_DIR"/boot/config-*)
VMLINUZ=$(echo "$KERNEL_DIR"/boot/vmlinuz-*)
KREL=${VMLINUZ##*/vmlinuz-}
[ -f "$KCONFIG" ] && [ -f "$VMLINUZ" ] || die 3 "kernel image or config missing in $KERNEL_DIR"
for opt in CAN CAN_RAW CAN_DEV CAN_VCAN; do
  grep -Eq "^CONFIG_$opt=[ym]" "$KCONFIG" || die 3 "kernel $KREL lacks CONFIG_$opt"
done
# Boot the uncompressed ELF vmlinux through its PVH entry point when possible: under TCG the
# bzImage's own XZ decompressor costs about 3 s per boot. Everything goes through files, no
# pipes: with pipefail a `tail | xz` pipeline can fail with 141 and silently change the result.
KERNEL_IMG=$KERNEL_DIR/vmlinux
if [ ! -e "$KERNEL_DIR/vmlinux.checked" ]; then
  rm -f "$KERNEL_IMG"
  if grep -q '^CONFIG_PVH=y' "$KCONFIG"; then
    LC_ALL=C grep -obUaP '\xfd7zXZ\x00' "$VMLINUZ" >"$KERNEL_DIR/xz-offsets" || true
    off=$(LC_ALL=C sed -n '1s/:.*//p' "$KERNEL_DIR/xz-offsets" | tr -cd '0-9')
    if [ -n "$off" ]; then
      tail -c +$((off + 1)) "$VMLINUZ" >"$KERNEL_DIR/vmlinux.xz"
      if xz -dc --single-stream "$KERNEL_DIR/vmlinux.xz" >"$KERNEL_IMG.tmp" 2>/dev/null \
         && [ "$(head -c4 "$KERNEL_IMG.tmp" | od -An -c | tr -d ' ')" = '177ELF' ]; then
        mv "$KERNEL_IMG.tmp" "$KERNEL_IMG"
      fi
      rm -f "$KERNEL_DIR/vmlinux.xz" "$KERNEL_IMG.tmp"
    fi
  fi
  touch "$KERNEL_DIR/vmlinux.checked"
fi
[ -f "$KERNEL_IMG" ] || KERNEL_IMG=$VMLINUZ

# ------------------------------------------------------------------------------- base initramfs
# Base archive (cached): busybox, the kernel modules in load order, can-utils with the host's
# libc, and /init. The per-run archive (test binaries, guest script) is appended to it: the
# kernel unpacks concatenated cpio archives in order.
BUSYBOX=$BUSYBOX_DIR/bin/busybox
[ -x "$BUSYBOX" ] || die 3 "busybox missing in $BUSYBOX_DIR"
MODDIR=$KERNEL_DIR/lib/modules/$KREL/kernel
CANUTILS_TOOLS=(candump cansend cangen canplayer canbusload cansequence cangw)

modfile() { find "$MODDIR" \( -name "$1.ko*" -o -name "${1//-/_}.ko*" \) -print -quit; }
declare -A MOD_SEEN=()
MOD_ORDER=()
add_module() {  # add_module NAME ROOT: copies NAME and (first) its dependencies, uncompressed
  local n=${1//_/-} root=$2 f dep deps
  [ -z "${MOD_SEEN[$n]:-}" ] || return 0
  MOD_SEEN[$n]=1
  f=$(modfile "$n")
  [ -n "$f" ] || die 3 "kernel module '$n' not found in $KREL (only net/can and drivers/net/can are unpacked)"
  case $f in
    *.ko.xz)  xz -dc "$f" >"$root/lib/modules/$n.ko" ;;
    *.ko.zst) zstd -dqc "$f" >"$root/lib/modules/$n.ko" ;;
    *.ko.gz)  gzip -dc "$f" >"$root/lib/modules/$n.ko" ;;
    *)        cp "$f" "$root/lib/modules/$n.ko" ;;
  esac
  # The package has no modules.dep: the dependencies are in the module's .modinfo section.
  deps=$(LC_ALL=C tr '\0' '\n' <"$root/lib/modules/$n.ko" | sed -n 's/^depends=//p' | sed -n 1p)
  for dep in ${deps//,/ }; do add_module "$dep" "$root"; done
  MOD_ORDER+=("$n")
}

write_init() {  # the guest's PID 1 (busybox ash)
  cat >"$1" <<'INIT_EOF'
#!/bin/sh
# PID 1 of the vcan HIL VM: set up vcan0 and vcan1, run /hil/guest.sh, send $HIL_OUT back, power off.
export PATH=/hil/bin:/bin:/usr/bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev 2>/dev/null
exec </dev/console >/dev/console 2>&1
mkdir -p /dev/shm /dev/pts /tmp /hil/out /hil/work
mount -t tmpfs shm /dev/shm
fatal() {
  echo "HIL-VM: FATAL: $*"
  poweroff -f
}
echo "HIL-VM: init uptime=$(cut -d' ' -f1 /proc/uptime)"
for m in $(cat /lib/modules/load-order); do
  insmod "/lib/modules/$m.ko" || fatal "insmod $m failed"
done
for i in vcan0 vcan1; do  # vcan1: the second bus of the multi-bus tests
  ip link add dev $i type vcan || fatal "cannot create $i"
  ip link set dev $i up || fatal "cannot set $i up"
done
[ -r /hil/env.sh ] || fatal "/hil/env.sh missing (per-run archive not loaded)"
. /hil/env.sh
echo "HIL-VM: test-start uptime=$(cut -d' ' -f1 /proc/uptime) kernel=$(uname -r) mode=$HIL_MODE"
cd /hil/work
{ sh /hil/guest.sh "$@"; echo $? >/tmp/guest.rc; } 2>&1 | tee /hil/out/guest.log
rc=$(cat /tmp/guest.rc 2>/dev/null || echo 255)
echo
echo "HIL-VM: test-end rc=$rc uptime=$(cut -d' ' -f1 /proc/uptime)"
cd /hil/out && tar -cf /tmp/results.tar . && gzip -1 /tmp/results.tar \
  || fatal "cannot pack $HIL_OUT"
size=$(wc -c </tmp/results.tar.gz)
sum=$(md5sum /tmp/results.tar.gz | cut -d' ' -f1)
# Closing the serial port waits until its output has been sent, so the file is complete.
{ echo "HIL-RESULTS-BEGIN"; base64 /tmp/results.tar.gz;
  echo "HIL-RESULTS-END size=$size md5=$sum rc=$rc"; } >/dev/ttyS1
echo "HIL-VM: results-sent bytes=$size"
poweroff -f
INIT_EOF
  chmod 755 "$1"
}


t=$(us_now)
CANUTILS_BIN=$CANUTILS_DIR/usr/bin
for tool in "${CANUTILS_TOOLS[@]}"; do [ -x "$CANUTILS_BIN/$tool" ] || die 3 "can-utils lacks $tool"; done
# Shared libraries of the can-utils tools: from the can-utils tree if packaged there, else the
# host's (libc and the dynamic loader; ldd runs the host loader on them).
LIBS=$(for tool in "${CANUTILS_TOOLS[@]}"; do
         LD_LIBRARY_PATH=$CANUTILS_DIR/usr/lib/x86_64-linux-gnu ldd "$CANUTILS_BIN/$tool"
       done | awk '/=> \// {print $3} /^\t\/[^ ]+ \(/ {print $1}' | sort -u)
[ -n "$LIBS" ] || die 3 "ldd found no libraries for the can-utils tools"
BASE_KEY=$( { md5sum "$SELF" "$GUEST_LIB" | cut -d' ' -f1
              echo "$(stem "$KERNEL_DEB") $(basename "$BUSYBOX_DIR") $(basename "$CANUTILS_DIR")"
              printf '%s\n' "${EXTRA_MODULES[@]}"
              for l in $LIBS; do md5sum "$(readlink -f "$l")"; done; } | md5sum | cut -c1-16)
BASE_CPIO=$CACHE/initramfs/base-$BASE_KEY.cpio
if [ ! -s "$BASE_CPIO" ]; then
  mkdir -p "$CACHE/initramfs"
  root=$CACHE/initramfs/root.tmp
  rm -rf "$root"; mkdir -p "$root"/{bin,dev,proc,sys,tmp,lib/modules,hil/bin,hil/data}
  cp "$BUSYBOX" "$root/bin/busybox"
  for a in $("$BUSYBOX" --list); do [ "$a" = busybox ] || ln -s busybox "$root/bin/$a"; done
  for m in can can-raw can-dev vcan "${EXTRA_MODULES[@]}"; do add_module "$m" "$root"; done
  printf '%s\n' "${MOD_ORDER[@]}" >"$root/lib/modules/load-order"
  for tool in "${CANUTILS_TOOLS[@]}"; do cp "$CANUTILS_BIN/$tool" "$root/bin/"; done
  for l in $LIBS; do
    mkdir -p "$root$(dirname "$l")"
    cp -L "$l" "$root$l"
  done
  mknod "$root/dev/console" c 5 1 2>/dev/null || true  # else /init uses devtmpfs's console
  write_init "$root/init"
  cp "$GUEST_LIB" "$root/hil/lib.sh"
  (cd "$root" && find . | "$BUSYBOX" cpio -o -H newc 2>/dev/null) >"$BASE_CPIO.tmp" \
    || die 3 "building the base initramfs failed"
  mv "$BASE_CPIO.tmp" "$BASE_CPIO"
  echo "${MOD_ORDER[*]}" >"$BASE_CPIO.modules"
  rm -rf "$root"
  find "$CACHE/initramfs" -maxdepth 1 -name 'base-*' ! -name "base-$BASE_KEY.*" -delete
fi
phase_add build $(( $(us_now) - t ))

if [ "$PREPARE_ONLY" = 1 ]; then
  info "cache ready in $CACHE (download $(fmt_s ${PHASE_US[download]})s, extract $(fmt_s ${PHASE_US[extract]})s, build $(fmt_s ${PHASE_US[build]})s)"
  exit 0
fi

# ------------------------------------------------------------------------------- per-run archive
t=$(us_now)
if [ -e "$OUT" ]; then
  [ -d "$OUT" ] || die 2 "--out '$OUT' exists and is not a directory"
  if [ -n "$(ls -A "$OUT")" ] && [ ! -e "$OUT/.hil-out" ]; then
    die 2 "--out '$OUT' is not empty and not a previous HIL result directory; refusing to clear it"
  fi
  find "$OUT" -mindepth 1 -delete
fi
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
touch "$OUT/.hil-out"
WORK=$OUT/vm-work
mkdir -p "$WORK/root/hil/bin" "$WORK/root/hil/data"
for f in "${BINS[@]}"; do cp "$f" "$WORK/root/hil/bin/"; done
for f in "${DATAS[@]}"; do cp "$f" "$WORK/root/hil/data/"; done
cp "$GUEST_SCRIPT" "$WORK/root/hil/guest.sh"
squote() { local s=${1//\'/\'\\\'\'}; printf "'%s'" "$s"; }
MODE=vm-icount; [ "$REALTIME" = 1 ] && MODE=vm-realtime
{
  echo "# generated by $PROG"
  for kv in "HIL_IFACE=vcan0" "HIL_IFACE2=vcan1" "HIL_BIN=/hil/bin" "HIL_DATA=/hil/data" "HIL_OUT=/hil/out" \
            "HIL_LIB=/hil/lib.sh" "HIL_MODE=$MODE" "${GENVS[@]}"; do
    echo "export ${kv%%=*}=$(squote "${kv#*=}")"
  done
  printf 'set --'
  for a in "${GARGS[@]}"; do printf ' %s' "$(squote "$a")"; done
  echo
} >"$WORK/root/hil/env.sh"
(cd "$WORK/root" && find . | "$BUSYBOX" cpio -o -H newc 2>/dev/null) >"$WORK/run.cpio" \
  || die 3 "building the per-run initramfs failed"
cat "$BASE_CPIO" "$WORK/run.cpio" >"$WORK/initramfs.cpio"
rm -rf "$WORK/root" "$WORK/run.cpio"
flock -u 9
phase_add build $(( $(us_now) - t ))

# ------------------------------------------------------------------------------- boot + test
QEMU=$QEMU_DIR/usr/bin/qemu-system-x86_64
[ -x "$QEMU" ] || die 3 "qemu-system-x86_64 missing in $QEMU_DIR"
export LD_LIBRARY_PATH=$QEMU_DIR/usr/lib/x86_64-linux-gnu:$QEMU_DIR/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}
QEMU_LDD=$(ldd "$QEMU" 2>&1 || true)
if [[ $QEMU_LDD == *"not found"* ]]; then
  grep 'not found' <<<"$QEMU_LDD" >&2
  die 3 "qemu misses shared libraries (clear $CACHE/manifest.txt to re-resolve the package set)"
fi
ACCEL=(-accel tcg)
[ "$REALTIME" = 1 ] || ACCEL+=(-icount "shift=$ICOUNT_SHIFT,sleep=off")
CONSOLE=$OUT/vm-console.log
RESULTS_RAW=$WORK/results.raw
QEMU_CMD=("$QEMU" -L "$QEMU_DIR/usr/share/qemu" -L "$QEMU_DIR/usr/share/seabios"
  -nodefaults -machine pc -cpu "$CPU" -smp 1 -m "$MEMORY" "${ACCEL[@]}"
  -display none -no-reboot -nic none
  -serial "file:$CONSOLE" -serial "file:$RESULTS_RAW"
  -kernel "$KERNEL_IMG" -initrd "$WORK/initramfs.cpio"
  -append "console=ttyS0 panic=-1 quiet loglevel=3")
printf '%q ' "${QEMU_CMD[@]}" >"$OUT/vm-qemu-cmd.txt"; echo >>"$OUT/vm-qemu-cmd.txt"
: >"$CONSOLE"
info "booting $(basename "$KERNEL_IMG") ($KREL, modules: $(cat "$BASE_CPIO.modules")) in $MODE mode"
T_LAUNCH=$(us_now)
timeout -k 5 "$TIMEOUT" "${QEMU_CMD[@]}" </dev/null >"$WORK/qemu.out" 2>&1 &
QPID=$!
TAILPID=""
cleanup() {
  kill "$QPID" 2>/dev/null || true
  [ -z "$TAILPID" ] || kill "$TAILPID" 2>/dev/null || true
}
trap cleanup EXIT
trap 'exit 130' INT TERM
if [ "$VERBOSE" = 1 ]; then
  tail -n +1 -f --pid="$QPID" "$CONSOLE" >&2 &
  TAILPID=$!
fi
T_START="" T_END=""
while kill -0 "$QPID" 2>/dev/null; do
  if [ -z "$T_START" ] && grep -q 'HIL-VM: test-start' "$CONSOLE"; then T_START=$(us_now); fi
  if [ -z "$T_END" ] && grep -q 'HIL-VM: test-end' "$CONSOLE"; then T_END=$(us_now); fi
  sleep 0.1
done
set +e
wait "$QPID"
QRC=$?
set -e
T_EXIT=$(us_now)
[ -z "$TAILPID" ] || { wait "$TAILPID" 2>/dev/null || true; TAILPID=""; }
trap - EXIT
[ -n "$T_START" ] || ! grep -q 'HIL-VM: test-start' "$CONSOLE" || T_START=$T_EXIT
[ -n "$T_END" ] || ! grep -q 'HIL-VM: test-end' "$CONSOLE" || T_END=$T_EXIT

vm_fail() {
  echo "$PROG: error: $*" >&2
  if [ -s "$WORK/qemu.out" ]; then echo "--- qemu output:" >&2; tail -n 20 "$WORK/qemu.out" >&2; fi
  if [ -s "$CONSOLE" ]; then
    echo "--- last 40 lines of the guest console ($CONSOLE):" >&2
    tail -n 40 "$CONSOLE" | tr -d '\r' >&2
  else
    echo "--- the guest console is empty: the kernel did not start (too little --memory?) or" \
         "failed before its console came up" >&2
  fi
  echo "---" >&2
  exit 4
}

if [ "$QRC" = 124 ] || [ "$QRC" = 137 ]; then
  what="booting"; [ -z "$T_START" ] || what="running the guest script"
  [ -z "$T_END" ] || what="sending the results"
  vm_fail "timeout after ${TIMEOUT}s while $what"
fi
[ "$QRC" = 0 ] || vm_fail "qemu exited with status $QRC"
fatal=$(tr -d '\r' <"$CONSOLE" | sed -n 's/.*HIL-VM: FATAL: //p' | sed -n 1p)
[ -z "$fatal" ] || vm_fail "guest setup failed: $fatal"
[ -n "$T_START" ] || vm_fail "the VM powered off before the guest script started"
[ -n "$T_END" ] || vm_fail "the VM powered off while the guest script ran"

# ------------------------------------------------------------------------------- results
t=$(us_now)
tr -d '\r' <"$RESULTS_RAW" >"$WORK/results.txt"
END_LINE=$(grep '^HIL-RESULTS-END ' "$WORK/results.txt" || true)
grep -q '^HIL-RESULTS-BEGIN$' "$WORK/results.txt" && [ -n "$END_LINE" ] \
  || vm_fail "incomplete result stream from the guest (markers missing in $RESULTS_RAW)"
exp_size=$(sed -n 's/.* size=\([0-9]*\).*/\1/p' <<<"$END_LINE")
exp_md5=$(sed -n 's/.* md5=\([0-9a-f]*\).*/\1/p' <<<"$END_LINE")
GUEST_RC=$(sed -n 's/.* rc=\([0-9]*\).*/\1/p' <<<"$END_LINE")
sed -n '/^HIL-RESULTS-BEGIN$/,/^HIL-RESULTS-END /p' "$WORK/results.txt" | sed '1d;$d' \
  | base64 -d >"$WORK/results.tar.gz" || vm_fail "cannot decode the result stream"
got_size=$(stat -c %s "$WORK/results.tar.gz")
got_md5=$(md5sum "$WORK/results.tar.gz" | cut -d' ' -f1)
[ "$got_size" = "$exp_size" ] && [ "$got_md5" = "$exp_md5" ] \
  || vm_fail "corrupt result stream: $got_size bytes md5 $got_md5, guest sent $exp_size bytes md5 $exp_md5"
tar -xzmf "$WORK/results.tar.gz" -C "$OUT" || vm_fail "cannot unpack the results"
[ "$KEEP_WORK" = 1 ] || rm -rf "$WORK"
T_DONE=$(us_now)
phase_add collect $(( T_DONE - T_END ))
phase_add boot $(( T_START - T_LAUNCH ))
phase_add test $(( T_END - T_START ))

{
  echo "mode=$MODE kernel=$KREL cpu=$CPU"
  for p in download extract build boot test collect; do
    echo "$p=$(fmt_s "${PHASE_US[$p]:-0}")s"
  done
  echo "total=$(fmt_s $(( T_DONE - T0 )))s"
} >"$OUT/vm-timings.txt"
info "timings: $(tr '\n' ' ' <"$OUT/vm-timings.txt")"
if [ "$GUEST_RC" != 0 ]; then
  echo "$PROG: guest script failed with exit status $GUEST_RC; its output:" >&2
  tail -n 40 "$OUT/guest.log" >&2
  if grep -q 'Illegal instruction' "$OUT/guest.log" "$CONSOLE"; then
    echo "$PROG: hint: a binary uses instructions qemu's CPU model lacks (-march=native" \
         "with AVX-512?): build it for x86-64-v3 or lower" >&2
  fi
  exit 1
fi
info "guest script passed; results in $OUT"
exit 0
