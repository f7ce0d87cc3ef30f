#!/usr/bin/env bash
# CLI tests: the real designer executable; exit codes, messages, and that bad input
# leaves no output behind. Usage: cli_test.sh <designer> <source dir>
set -uo pipefail
designer=$1
source_dir=$2
source "$(dirname "$0")/../lib.sh"

# expect <name> <exit code> <regex the output must match> -- <args...>
expect() {
  local name=$1 code=$2 pattern=$3
  shift 4
  local out="$work/out-$name"
  local output status
  output=$("$designer" "$@" 2>&1)
  status=$?
  if [[ $status -ne $code ]]; then
    fail "$name: exit $status, expected $code"; echo "$output" | head -20; return
  fi
  if ! grep -qE -- "$pattern" <<<"$output"; then
    fail "$name: output does not match /$pattern/"; echo "$output" | head -20; return
  fi
  if [[ $code -eq 2 ]] && compgen -G "$work/geom*" > /dev/null; then
    fail "$name: bad input left files behind: $(ls "$work")"; rm -rf "$work"/geom*; return
  fi
  pass "$name"
}

out="$work/geom"
expect help 0 "--dz-max" -- export --help
expect params 0 "barrel.d_z_max_mm = 50" -- params
expect version 0 "designer 0.1.0" -- --version
expect no_command 2 "bad input" --

# Bad input: one clear message naming key, value and allowed range; exit 2; no output.
expect dz_below_d 2 "barrel.d_z_max_mm = 30: must be >= barrel.d_mm \(35 mm\)" -- export --dz-max 30 --out "$out"
expect phi_zero 2 "barrel.phi_z_deg = 0: must be > 0 and < 90" -- export --phi 0 --out "$out"
expect phi_90 2 "barrel.phi_z_deg = 90: must be > 0 and < 90" -- export --phi 90 --out "$out"
expect groove_depth 2 "barrel.grooves.depth_mm = 15: must be < barrel.wall_thickness_mm \(15 mm\)" -- \
  export --set barrel.grooves.depth_mm=15 --out "$out"
expect groove_width 2 "barrel.grooves.width_mm = 14: must be < 13.394 mm" -- export --set barrel.grooves.width_mm=14 --out "$out"
expect pitch 2 "screw.pitch_mm = 3: must be > screw.flight_width_mm x screw.flights \(3.5 mm\)" -- \
  export --set screw.pitch_mm=3 --out "$out"
expect flight_depth 2 "screw.flight_depth_mm = 17.5: must be < barrel.d_mm / 2 \(17.5 mm\)" -- \
  export --set screw.flight_depth_mm=17.5 --out "$out"
expect conical_root 2 "screw.filling_extra_depth_mm = 9: must be < 9 mm: the root under the filling zone" -- \
  export --set screw.filling_extra_depth_mm=9 --out "$out"
expect flights 2 "screw.flights = 7: must be between 1 and 6" -- export --set screw.flights=7 --out "$out"
expect negative_length 2 "hopper.height_mm = -5: must be a finite length > 0 mm" -- export --set hopper.height_mm=-5 --out "$out"
expect zero_length 2 "barrel.filling_length_mm = 0: must be a finite length > 0 mm" -- \
  export --set barrel.filling_length_mm=0 --out "$out"
expect nan_length 2 "screw.clearance_mm = nan: must be a finite length > 0 mm" -- export --set screw.clearance_mm=nan --out "$out"
expect unknown_format 2 "--format = step,dwg: unknown format 'dwg' \(allowed: step, stl, obj, ply, gltf, glb, 3mf\)" -- \
  export --format step,dwg --out "$out"
expect unknown_parameter 2 "unknown parameter 'barrel.colour'" -- export --set barrel.colour=red --out "$out"
expect missing_file 2 "--study = $work/none.toml: no such file" -- export --study "$work/none.toml" --out "$out"
expect unreadable_file 2 "--study = $work: no such file" -- export --study "$work" --out "$out"

cat > "$work/bad.toml" <<'TOML'
[barrel]
d_mm = "35"
diameter_mm = 35
[screw]
flights = 1.5
TOML
expect file_problems_at_once 2 "bad input \(3 problems\)" -- export --study "$work/bad.toml" --out "$out"
expect wrong_type 2 "bad.toml:2: barrel.d_mm: wrong type: expected a number" -- export --study "$work/bad.toml" --out "$out"
expect unknown_key 2 "bad.toml:3: barrel.diameter_mm: unknown key" -- export --study "$work/bad.toml" --out "$out"

cat > "$work/bad_values.toml" <<'TOML'
[barrel]
d_z_max_mm = 20
[screw]
pitch_mm = 2
TOML
expect values_with_lines 2 "bad_values.toml:2: barrel.d_z_max_mm = 20: must be >= barrel.d_mm" -- \
  export --study "$work/bad_values.toml" --out "$out"

# A real export through the CLI, with flags overriding the study file.
expect export_ok 0 "wrote $out" -- export --study "$source_dir/sweeps/default.toml" --dz-max 50 --phi 10 --grooves 8 \
  --format step,stl,glb --out "$out"
for file in cad/barrel.step cad/screw.step cad/hopper.step meshes/barrel_bore.stl meshes/screw.stl \
  meshes/hopper_walls.stl meshes/outlet.stl meshes/insertion.stl meshes/barrel_bore.glb mesh_report.json \
  half_section.svg study.toml; do
  if [[ -s "$out/$file" ]]; then pass "export_ok: $file"; else fail "export_ok: missing $file"; fi
done
if head -c 5 "$out/meshes/screw.stl" | grep -q solid && grep -q '"passed": true' "$out/mesh_report.json" &&
  grep -q "ISO-10303-21" "$out/cad/barrel.step" && ! grep -q "$work" "$out/cad/barrel.step" &&
  grep -q "d_z_max_mm = 50" "$out/study.toml" && grep -q "<svg" "$out/half_section.svg"; then
  pass "export_ok: file contents"
else
  fail "export_ok: file contents"
fi
rm -rf "$out"
finish
