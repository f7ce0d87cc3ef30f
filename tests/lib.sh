# Shared by the shell tests: a scratch folder, pass/fail counters, and the closing
# "N passed, M failed" line that CTest output and CI read. Source it, then call finish.
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0
pass() { echo "ok   $1"; passed=$((passed + 1)); }
fail() { echo "FAIL $1"; failed=$((failed + 1)); }
# bad <what> <pattern> <flags...>: "$designer" "${args[@]}" <flags> --out $work/bad must exit 2,
# print <pattern> (the parameter it names) and write nothing.
bad() {
  local what=$1 pattern=$2
  shift 2
  "$designer" "${args[@]}" "$@" --out "$work/bad" > "$work/bad.txt" 2>&1
  local status=$?
  [[ $status -eq 2 ]] && grep -q -- "$pattern" "$work/bad.txt" && [[ ! -e "$work/bad" ]] &&
    pass "bad input ($what): exit 2, names $pattern, writes nothing" ||
    { fail "bad input ($what): exit $status"; cat "$work/bad.txt"; }
}
finish() {
  echo "$passed passed, $failed failed"
  [[ $failed -eq 0 ]]
}
