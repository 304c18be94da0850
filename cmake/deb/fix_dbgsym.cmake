# SPDX-License-Identifier: Apache-2.0
# CPack post-build script: mends the -dbgsym package CPack 3.25 writes beside the .deb.
#  - Its md5sums name the files by their paths in CPack's staging directory; dpkg --verify and
#    lintian need them relative to the root.
#  - It has no copyright or changelog: like debhelper's dbgsym packages, its documentation
#    directory becomes a symlink to that of the package it depends on at the same version.
find_program(_dpkg_deb dpkg-deb REQUIRED)
find_program(_md5sum md5sum REQUIRED)
foreach(_pkg IN LISTS CPACK_PACKAGE_FILES)
  if(NOT _pkg MATCHES "-dbgsym_.*\\.ddeb$")
    continue()
  endif()
  get_filename_component(_dir "${_pkg}" DIRECTORY)
  set(_root "${_dir}/dbgsym-mend")
  file(REMOVE_RECURSE "${_root}")
  execute_process(COMMAND ${_dpkg_deb} -R "${_pkg}" "${_root}" COMMAND_ERROR_IS_FATAL ANY)
  file(MAKE_DIRECTORY "${_root}/usr/share/doc")
  file(CREATE_LINK "${CPACK_PACKAGE_NAME}" "${_root}/usr/share/doc/${CPACK_PACKAGE_NAME}-dbgsym" SYMBOLIC)
  file(GLOB_RECURSE _files RELATIVE "${_root}" "${_root}/usr/*")
  list(SORT _files)
  set(_sums "")
  foreach(_f IN LISTS _files)
    if(IS_SYMLINK "${_root}/${_f}" OR IS_DIRECTORY "${_root}/${_f}")
      continue()
    endif()
    file(MD5 "${_root}/${_f}" _md5)
    string(APPEND _sums "${_md5}  ${_f}\n")
  endforeach()
  file(WRITE "${_root}/DEBIAN/md5sums" "${_sums}")
  execute_process(COMMAND ${_dpkg_deb} --root-owner-group -Zxz -b "${_root}" "${_pkg}" OUTPUT_QUIET COMMAND_ERROR_IS_FATAL ANY)
  file(REMOVE_RECURSE "${_root}")
endforeach()
