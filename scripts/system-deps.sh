#!/usr/bin/env bash
# Open3D's wheel links libusb-1.0 (for RealSense support) but does not ship it.
set -euo pipefail
export PATH="$PATH:/sbin:/usr/sbin"
# (read the whole cache first: `grep -q` closing the pipe early would fail under pipefail)
libs=$(ldconfig -p 2>/dev/null || true)
if grep -q 'libusb-1\.0\.so\.0' <<<"$libs"; then
  exit 0
fi
if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
  echo "topgrasp needs libusb-1.0 for Open3D: install it (Debian/Ubuntu: apt-get install libusb-1.0-0)" >&2
  exit 1
fi
echo "installing libusb-1.0-0 (needed by Open3D) ..."
apt-get update -qq
DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libusb-1.0-0 >/dev/null
