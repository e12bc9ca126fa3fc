#!/usr/bin/env bash
# The PCL C++ speed anchor: builds ../shared/anchors/pcl_pipeline.cpp (installing libpcl-dev
# when it is missing) and, given arguments, runs it.
#
#   bash bench/pcl_anchor.sh                      build if needed; print the binary's path
#   bash bench/pcl_anchor.sh SCENE.pcd [--voxel] [--repeat N] ...
#                                                 build if needed; run it (prints `RESULT {json}`)
#
# The binary goes to bench/build/ (ignored by git via `build/`), or to $PCL_ANCHOR_BUILD.
# It is rebuilt only when the source is newer than it. Messages go to stderr so that stdout
# is only the path or the anchor's own output (bench/run.py reads it).
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
src="${PCL_ANCHOR_SRC:-$here/../../shared/anchors/pcl_pipeline.cpp}"
build="${PCL_ANCHOR_BUILD:-$here/build}"
bin="$build/pcl_pipeline"
modules="pcl_io pcl_segmentation pcl_surface pcl_filters pcl_search pcl_kdtree pcl_common pcl_sample_consensus"

say() { echo "pcl_anchor: $*" >&2; }

have_toolchain() {
  command -v g++ >/dev/null && command -v pkg-config >/dev/null \
    && pkg-config --exists $modules
}

install_deps() {
  if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
    say "PCL 1.13 development files not found and cannot install them here (needs root and apt-get): install libpcl-dev, g++ and pkg-config"
    exit 1
  fi
  say "installing libpcl-dev, g++, pkg-config with apt-get (first time only; large download) ..."
  # -qq and >/dev/null: apt's progress would bury the benchmark's output; failures still
  # print their errors on stderr and stop the script (set -e).
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libpcl-dev g++ pkg-config >/dev/null
}

if [ ! -f "$src" ]; then
  say "anchor source not found: $src"
  exit 1
fi

if [ ! -x "$bin" ] || [ "$src" -nt "$bin" ]; then
  have_toolchain || install_deps
  if ! have_toolchain; then
    say "pkg-config still cannot find: $modules"
    exit 1
  fi
  mkdir -p "$build"
  say "building $bin (about 25 s) ..."
  # Build to a temporary name and move it into place, so an interrupted build or a
  # concurrent run never sees a half-written binary.
  tmp="$(mktemp "$build/pcl_pipeline.XXXXXX")"
  trap 'rm -f "$tmp"' EXIT
  # shellcheck disable=SC2046  # pkg-config's flags must split into words
  g++ -O2 -std=c++17 "$src" -o "$tmp" $(pkg-config --cflags --libs $modules)
  chmod 755 "$tmp"  # mktemp made it 0600
  mv -f "$tmp" "$bin"
  trap - EXIT
fi

if [ $# -eq 0 ]; then
  echo "$bin"
else
  exec "$bin" "$@"
fi
