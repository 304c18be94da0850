#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Checks of what gets deployed (run by ctest, see CMakeLists.txt):
#   check_deploy.sh install <build> <scratch> <cmake> <toolchain|-> <emulator|-> <programs...>
#     cmake --install into a DESTDIR: programs, headers, the package files, configs, the unit;
#     then a consumer project finds sslbpinn in it, builds and runs (under the emulator).
#   check_deploy.sh deb <build> <scratch> <cpack> <programs...>
#     cpack -G DEB: the package's name, version, architecture, depends, postinst and file list
#     (man pages, copyright, changelog); stripped programs whose debug files are in the -dbgsym.
#   check_deploy.sh lint <scratch of deb>
#     lintian on both packages: any error or warning fails; exit 77 (skipped) without lintian.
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
  for f in include/sslbpinn/core/controller.hpp include/sslbpinn/core/trajectory.hpp include/sslbpinn/version.hpp \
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
  [[ $(dpkg-deb -f "$deb" Version) == "$VERSION" ]] || fail "version $(dpkg-deb -f "$deb" Version), expected $VERSION"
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
  for f in usr/share/doc/sslbpinn-rt/copyright usr/share/doc/sslbpinn-rt/changelog.gz; do
    grep -q " \./$f\$" "$scratch/contents" || fail "$f not in the package"
  done
  mkdir "$scratch/root"; dpkg-deb -x "$deb" "$scratch/root"
  zcat "$scratch/root/usr/share/doc/sslbpinn-rt/changelog.gz" | head -1 | grep -q "^sslbpinn-rt ($VERSION) " ||
    fail "the changelog's first entry is not version $VERSION"
  if [[ ${MAN_PAGES:-0} == 1 ]]; then
    for p in "${progs[@]}"; do
      page=$scratch/root/usr/share/man/man1/$p.1.gz
      [[ -f $page ]] || fail "no man page for $p"
      zcat "$page" | grep -q "^\.TH ${p^^} \"1\" .*\"sslbpinn-rt $VERSION\"" || fail "$p.1: no title line with version $VERSION"
    done
    zcat "$scratch/root/usr/share/man/man1/sslbpinn-fw.1.gz" | grep -q '^\.SH "EXIT STATUS"' || fail "sslbpinn-fw.1 lacks EXIT STATUS"
  fi
  # Stripped programs; each one's debug file, by build id, in the -dbgsym package.
  ddebs=("$scratch"/sslbpinn-rt-dbgsym_*.ddeb)
  [[ -f ${ddebs[0]} ]] || fail "no sslbpinn-rt-dbgsym package"
  [[ $(dpkg-deb -f "${ddebs[0]}" Depends) == "sslbpinn-rt (= $VERSION)" ]] || fail "dbgsym Depends: $(dpkg-deb -f "${ddebs[0]}" Depends)"
  mkdir "$scratch/dbgsym"; dpkg-deb -x "${ddebs[0]}" "$scratch/dbgsym"
  for p in "${progs[@]}"; do
    bin=$scratch/root/usr/bin/$p
    ! readelf -S --wide "$bin" | grep -qE ' \.(symtab|debug_info) ' || fail "$p is not stripped"
    id=$(readelf -n "$bin" | sed -n 's/^ *Build ID: *//p')
    [[ -n $id ]] || fail "$p has no build id"
    dbg=$scratch/dbgsym/usr/lib/debug/.build-id/${id:0:2}/${id:2}.debug
    [[ -f $dbg ]] || fail "no debug file for $p ($dbg)"
    readelf -S --wide "$dbg" | grep -q ' \.symtab ' || fail "$p's debug file has no symbols"
    if [[ ${DEBUG_INFO:-0} == 1 ]]; then
      readelf -S --wide "$dbg" | grep -q ' \.debug_line ' || fail "$p's debug file has no line tables"
    fi
  done
  ;;
lint)
  scratch=$1
  command -v lintian >/dev/null || { echo "lintian not installed (apt-get install lintian): skipped"; exit 77; }
  pkgs=("$scratch"/sslbpinn-rt_*.deb "$scratch"/sslbpinn-rt-dbgsym_*.ddeb)
  for p in "${pkgs[@]}"; do [[ -f $p ]] || fail "no package $p (deploy.deb makes them)"; done
  # Every tag is shown; errors and warnings fail. The remaining information tags are explained
  # in the README (Packaging).
  lintian --display-info --fail-on error,warning "${pkgs[@]}" || fail "lintian"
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
