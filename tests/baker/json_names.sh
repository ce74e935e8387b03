#!/usr/bin/env bash
# Clip names come from file names, which need not be UTF-8: a Latin-1 "café.bvh" is baked and
# every --json output writes its name with U+FFFD for the byte that is not UTF-8 (nlohmann's
# strict dump used to throw, and the tool aborted after its work was done).
# Usage: json_names.sh MOCAPDB BVH WORK_DIR
set -euo pipefail
mocapdb="$1" bvh="$2" work="$3"
rm -rf "$work"
mkdir -p "$work/in"
name=$'caf\xe9'
cp "$bvh" "$work/in/$name.bvh"
expected=$'"caf\xef\xbf\xbd"'  # U+FFFD in UTF-8
check() {  # check WHAT COMMAND...: the command succeeds and its output names the clip
  local what="$1" out
  shift
  if ! out="$("$@")"; then
    echo "FAIL: $what exited with an error" >&2
    exit 1
  fi
  if [[ "$out" != *"$expected"* ]]; then
    echo "FAIL: $what does not name the clip as $expected:" >&2
    echo "$out" >&2
    exit 1
  fi
  echo "ok: $what"
}
check "list --json" "$mocapdb" list "$work/in" --json
"$mocapdb" bake "$work/db.mocapdb" "$work/in" --json >/dev/null
check "info --clips --json" "$mocapdb" info "$work/db.mocapdb" --clips --json
check "query --json" "$mocapdb" query "$work/db.mocapdb" "$work/in/$name.bvh" --json
# The text outputs keep the name's bytes as they are.
if [[ "$("$mocapdb" info "$work/db.mocapdb" --clips)" != *"$name"* ]]; then
  echo "FAIL: info --clips does not print the file's own name" >&2
  exit 1
fi
echo "ok: info --clips"
