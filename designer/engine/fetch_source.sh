#!/usr/bin/env bash
# Fetches Debian's source of LIGGGHTS 3.8.0 (bookworm), checks it, and unpacks a private,
# writable copy with our patches applied. Usage:
#   fetch_source.sh <download dir (cache)> <source dir> <designer/engine dir>
# Needs a deb-src line for bookworm (scripts/setup adds it). Debian's own patch tarball
# answers 404 on some mirrors, which makes `apt-get source` exit non-zero although the orig
# tarball arrived: we check the file and its hash, not the exit code (docs: ENGINE.md).
set -euo pipefail
download=$1
source_dir=$2
engine=$3
tarball=liggghts_3.8.0+repack1.orig.tar.xz
sha256=c18721d9a870c5170f03b91e4f1ffe13335c66ed1f0ff2c64ebd3be91c37867a

mkdir -p "$download"
check() { [[ -f "$download/$tarball" ]] && echo "$sha256  $download/$tarball" | sha256sum -c --status; }
if ! check; then
  echo "engine: fetching Debian's source package of liggghts 3.8.0"
  (cd "$download" && apt-get source --download-only liggghts=3.8.0+repack1-9 > apt-source.log 2>&1) || true
fi
if ! check; then
  echo "engine: could not get $tarball with sha256 $sha256" >&2
  echo "engine: apt needs a deb-src line for bookworm; scripts/setup adds one (see $download/apt-source.log)" >&2
  exit 1
fi

rm -rf "$source_dir"
mkdir -p "$source_dir"
tar -xf "$download/$tarball" -C "$source_dir" --strip-components=1
cd "$source_dir"
for patch in "$engine"/patches/*.patch; do
  patch -p1 --quiet < "$patch"
done
# dump mesh/vtk needs VTK headers and is not guarded by LAMMPS_VTK: we do not build it.
rm -f src/dump_mesh_vtk.cpp src/dump_mesh_vtk.h
"$engine/sync_engine_files.sh" "$source_dir" "$engine"
echo "engine: source ready in $source_dir"
