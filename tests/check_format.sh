#!/usr/bin/env bash
# Fails listing the files that clang-format would change (.clang-format at the top).
set -euo pipefail
cd "$1"
mapfile -t files < <(git ls-files '*.cpp' '*.hpp' 2>/dev/null || find designer tests -name '*.[ch]pp')
clang-format --dry-run --Werror "${files[@]}"
echo "format: ${#files[@]} files clean"
