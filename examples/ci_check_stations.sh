#!/usr/bin/env bash
# A CI check: every station of a warehouse must be reachable from the robot's base within its
# length budget. Builds the map and the SetInit once, answers all stations in one get-goal call,
# and fails (exit 1) with a report naming each station that is unreachable or over budget.
#
#   examples/ci_check_stations.sh [OUT_DIR] [STATIONS_CSV]
#
# STATIONS_CSV has a header line and rows name,x,y,max_length in the map's frame (metres for a
# ROS map). Environment: MAP (default: the bundled nav2 depot), BASE_X / BASE_Y (the base,
# default 2 2), CDT (the command, default "cdt"; e.g. "python -m cdt_cli"), PYTHON (python3).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
out="${1:-./out}"
stations="${2:-$here/stations.csv}"
map="${MAP:-$here/../maps/real/nav2_depot/depot.yaml}"
base_x="${BASE_X:-2}"
base_y="${BASE_Y:-2}"
read -r -a cdt <<<"${CDT:-cdt}"
python="${PYTHON:-python3}"

[[ -f "$stations" ]] || { echo "no stations file $stations" >&2; exit 2; }
mkdir -p "$out"

"${cdt[@]}" build-map "$map" -o "$out/map.cdtmap" --quiet >"$out/build-map.log"
"${cdt[@]}" set-init "$out/map.cdtmap" --start "$base_x" "$base_y" -o "$out/base.cdtinit" \
    >"$out/set-init.log"

# get-goal exits 3 when a station is unreachable and 4 when one is not in free space; both are
# reported below, so only other codes (2: bad input) stop the check here.
status=0
awk -F, 'NR > 1 && NF >= 3 { print $2, $3 }' "$stations" |
    "${cdt[@]}" get-goal "$out/base.cdtinit" --goals - --format jsonl >"$out/answers.jsonl" ||
    status=$?
if [[ $status -ne 0 && $status -ne 3 && $status -ne 4 ]]; then
    echo "get-goal failed with exit code $status" >&2
    exit "$status"
fi

"$python" - "$stations" "$out/answers.jsonl" <<'PY'
import csv
import json
import sys

with open(sys.argv[1], newline="") as f:
    stations = [row for row in csv.DictReader(f) if row.get("y")]
with open(sys.argv[2]) as f:
    answers = [json.loads(line) for line in f]
if len(answers) != len(stations):
    sys.exit(f"{len(stations)} stations but {len(answers)} answers")

failed = 0
print(f"{'station':<14}{'length':>10}{'budget':>10}  status")
for s, a in zip(stations, answers):
    budget = float(s["max_length"])
    if a.get("error"):
        length, status = "-", f"FAIL: {a['error']}"
    elif not a["reachable"]:
        length, status = "-", "FAIL: unreachable from the base"
    else:
        length = f"{a['length']:.2f}"
        status = "ok" if a["length"] <= budget else f"FAIL: {a['length'] - budget:.2f} over budget"
    failed += status != "ok"
    print(f"{s['name']:<14}{length:>10}{budget:>10.2f}  {status}")
if failed:
    sys.exit(f"{failed} of {len(stations)} stations fail their length budget")
print(f"all {len(stations)} stations reachable within budget")
PY
