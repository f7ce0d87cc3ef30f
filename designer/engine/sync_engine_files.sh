#!/usr/bin/env bash
# Copies our engine files (contact-model headers, the model whitelist) into the LIGGGHTS
# source, only where they differ, so that an edit recompiles just what depends on it.
# Usage: sync_engine_files.sh <source dir> <designer/engine dir>
set -euo pipefail
source_dir=$1
engine=$2
for file in "$engine"/src/*; do
  [[ -e "$file" ]] || continue
  cmp -s "$file" "$source_dir/src/$(basename "$file")" || cp "$file" "$source_dir/src/"
done
