# SPDX-License-Identifier: Apache-2.0
# SSLBPINN_DEB_ARCH: the Debian architecture of the target (empty if unknown).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(aarch64|arm64)$")
  set(SSLBPINN_DEB_ARCH arm64)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^arm")
  set(SSLBPINN_DEB_ARCH armhf)
elseif(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  set(SSLBPINN_DEB_ARCH amd64)
else()
  set(SSLBPINN_DEB_ARCH "")
endif()
