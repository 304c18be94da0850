#!/usr/bin/env bash
# Checks of what gets deployed (run by ctest, see CMakeLists.txt):
#   check_deploy.sh install <build> <scratch> <cmake> <toolchain|-> <emulator|-> <programs...>
#     cmake --install into a DESTDIR: programs, headers, the package files, configs, the unit;
#     then a consumer project finds sslbpinn in it, builds and runs (under the emulator).
#   check_deploy.sh deb <build> <scratch> <cpack> <programs...>
#     cpack -G DEB: the package's name, architecture, depends, postinst and file list.
#   check_deploy.sh unit <unit file> <scratch>
#     systemd-analyze verify, no diagnostics allowed; exit 77 (skipped) without systemd-analyze.
set -euo pipefail
mode=$1; shift
fail() { echo "FAIL: $*" >&2; exit 1; }
# program lists come from a generator expression that may leave an empty argument
programs() { local p; for p in "$@"; do [[ -z $p ]] || printf '%s\n' "$p"; done; }

case $mode in
install)
  build=$1 scratch=$2 cmake=$3 toolchain=$4 emulator=$5; shift 5
  rm -rf "$scratch"; mkdir -p "$scratch"
  dest=$scratch/root
  DESTDIR=$dest "$cmake" --install "$build" --prefix /usr >"$scratch/install.log"
  mapfile -t progs < <(programs "$@")
  for p in "${progs[@]}"; do [[ -f $dest/usr/bin/$p && -x $dest/usr/bin/$p ]] || fail "program $p not installed"; done
  for f in include/sslbpinn/core/controller.hpp include/sslbpinn/core/trajectory.hpp \
           lib/cmake/sslbpinn/sslbpinnConfig.cmake lib/cmake/sslbpinn/sslbpinnConfigVersion.cmake \
           lib/cmake/sslbpinn/sslbpinnTargets.cmake share/sslbpinn/paper.toml \
           lib/systemd/system/sslbpinn-fw.service; do
    [[ -f $dest/usr/$f ]] || fail "$f not installed"
  done
  # Every public core header, no header of the other layers.
  (cd "$SRC/core/include" && find . -name '*.hpp') | while read -r h; do
    [[ -f $dest/usr/include/$h ]] || fail "core header $h not installed"
  done
  [[ ! -e $dest/usr/include/sslbpinn/hal ]] || fail "hal headers installed"
  args=(-S "$SRC/tests/deploy/consumer" -B "$scratch/consumer" -DCMAKE_PREFIX_PATH="$dest/usr"
        -DCMAKE_BUILD_TYPE=Release)
  [[ $toolchain == - ]] || args+=(-DCMAKE_TOOLCHAIN_FILE="$toolchain")
  "$cmake" "${args[@]}" >"$scratch/consumer-configure.log" || { cat "$scratch/consumer-configure.log"; fail "consumer configure"; }
  grep -q "$dest/usr/lib/cmake/sslbpinn" "$scratch/consumer/CMakeCache.txt" || fail "consumer did not use the installed package"
  "$cmake" --build "$scratch/consumer" || fail "consumer build"
  run=()
  [[ $emulator == - ]] || IFS=';' read -r -a run <<<"$emulator"
  "${run[@]}" "$scratch/consumer/consumer" || fail "consumer run"
  ;;
deb)
  build=$1 scratch=$2 cpack=$3; shift 3
  rm -rf "$scratch"; mkdir -p "$scratch"
  "$cpack" -G DEB --config "$build/CPackConfig.cmake" -B "$scratch" >"$scratch/cpack.log" 2>&1 || { cat "$scratch/cpack.log"; fail "cpack"; }
  debs=("$scratch"/sslbpinn-rt_*.deb)
  [[ ${#debs[@]} -eq 1 && -f ${debs[0]} ]] || fail "expected one sslbpinn-rt_*.deb in $scratch"
  deb=${debs[0]}
  [[ $(dpkg-deb -f "$deb" Package) == sslbpinn-rt ]] || fail "package name"
  [[ -n $(dpkg-deb -f "$deb" Maintainer) ]] || fail "no maintainer"
  [[ $(dpkg-deb -f "$deb" Architecture) == "$DEB_ARCH" ]] || fail "architecture $(dpkg-deb -f "$deb" Architecture), expected $DEB_ARCH"
  depends=$(dpkg-deb -f "$deb" Depends)
  echo "Depends: $depends"
  grep -q 'libc6' <<<"$depends" || fail "Depends lacks libc6"
  grep -q 'libstdc++6' <<<"$depends" || fail "Depends lacks libstdc++6"
  dpkg-deb -c "$deb" >"$scratch/contents"
  mapfile -t progs < <(programs "$@")
  for f in "${progs[@]/#/usr/bin/}" usr/include/sslbpinn/core/controller.hpp \
           usr/lib/cmake/sslbpinn/sslbpinnConfig.cmake usr/share/sslbpinn/paper.toml \
           usr/lib/systemd/system/sslbpinn-fw.service; do
    grep -q " \./$f\$" "$scratch/contents" || { cat "$scratch/contents"; fail "$f not in the package"; }
  done
  mkdir "$scratch/control"; dpkg-deb -e "$deb" "$scratch/control"
  [[ -x $scratch/control/postinst ]] || fail "no postinst"
  grep -q 'adduser --system' "$scratch/control/postinst" || fail "postinst does not add the user"
  ;;
unit)
  unit=$1 scratch=$2
  command -v systemd-analyze >/dev/null || { echo "systemd-analyze not available: skipped"; exit 77; }
  rm -rf "$scratch"; mkdir -p "$scratch"
  # The unit as installed, except that ExecStart points to a stand-in (the program is not
  # installed on the build machine): verify checks that the commands exist.
  printf '#!/bin/sh\nexit 0\n' >"$scratch/sslbpinn-fw"; chmod +x "$scratch/sslbpinn-fw"
  grep -q '^ExecStart=/usr/bin/sslbpinn-fw ' "$unit" || fail "ExecStart is not /usr/bin/sslbpinn-fw"
  sed "s|^ExecStart=/usr/bin/sslbpinn-fw |ExecStart=$scratch/sslbpinn-fw |" "$unit" >"$scratch/sslbpinn-fw.service"
  out=$(systemd-analyze verify "$scratch/sslbpinn-fw.service" 2>&1) || { echo "$out"; fail "systemd-analyze verify"; }
  [[ -z $out ]] || { echo "$out"; fail "systemd-analyze verify reported diagnostics"; }
  for k in User=sslbpinn Restart=no LimitRTPRIO=99 LimitMEMLOCK=infinity CPUAffinity=1 NoNewPrivileges=yes \
           ProtectSystem=strict 'AmbientCapabilities=CAP_SYS_NICE CAP_IPC_LOCK CAP_NET_ADMIN' \
           'CapabilityBoundingSet=CAP_SYS_NICE CAP_IPC_LOCK CAP_NET_ADMIN' \
           'RestrictAddressFamilies=AF_CAN AF_NETLINK AF_UNIX'; do
    grep -qx "$k" "$unit" || fail "unit lacks $k"
  done
  ! grep -q '^RestrictRealtime=yes' "$unit" || fail "RestrictRealtime=yes forbids SCHED_FIFO"
  echo "systemd-analyze verify: clean"
  ;;
*) fail "unknown mode $mode" ;;
esac
echo OK
