#!/usr/bin/env bash
# The main job end to end on the embedded default data:
#   1. generate the full-range aero table from the thesis CFD (touchdown aero synth),
#   2. build the HDF5 aero databases (thesis CFD table and full-range table),
#   3. fly the ballistic verification scenarios (dragged sphere drop, tumbling brick, NESC check
#      cases, the dry booster falling engine-first on the built aero DB and on the thesis's linear
#      model) with both integrators,
#   4. fly the two nominal missions (data/missions/asds.toml, rtls.toml) with JSON summaries,
#      and export CZML replays of the booster descents for the viewer (`touchdown view out/replays`),
#   5. run the default dispersion campaign (data/campaigns/default.toml) with MAIN_RUNS runs
#      (default 500: about 20 s on 2 idle cores at 25 runs/s, session 6; the file's 10 000 is the performance campaign),
#   6. write its report (summary.json and report.html, docs/report.md),
#   7. replay its worst runs by miss distance at full rate, checked bit for bit against the
#      campaign records, as CZML beside the other replays,
#   8. print where everything is.
# Usage: [MAIN_RUNS=N] scripts/main_job.sh PATH/TO/touchdown OUTPUT_DIR
set -euo pipefail
td=$(realpath "$1")
out=${2:-out}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
runs=${MAIN_RUNS:-500}
mkdir -p "$out/aero" "$out/flights" "$out/replays" "$out/campaign" "$out/report"
out=$(realpath "$out")
cd "$here"

echo "== aero: synthesise the full-range table and build the databases" >&2
"$td" aero synth --cfd data/aero/thesis_cfd_alpha0.csv -o "$out/aero/booster_full.csv"
# The committed tables are what the vehicles use; tests check that the generators reproduce them.
"$td" aero build data/aero/booster_full.csv -o "$out/aero/booster_full.h5"
"$td" aero build data/aero/thesis_cfd_alpha0.csv --fill symmetric --ref-area-m2 10.5209 --ref-length-m 3.66 \
  --ref-span-m 3.66 --mrp-m 0 0 0 -o "$out/aero/thesis_cfd.h5"
"$td" aero synth --model thesis --cfd data/aero/thesis_cfd_alpha0.csv -o "$out/aero/thesis_linear.csv"
"$td" aero build data/aero/thesis_linear.csv -o "$out/aero/thesis_linear.h5"
"$td" aero info "$out/aero/booster_full.h5" > "$out/aero/booster_full.info.txt"
"$td" aero query "$out/aero/booster_full.h5" --mach 1.2 --alpha-deg 175 --json > "$out/aero/query_m1.2_a175.json"

echo "== fly: ballistic scenarios from data" >&2
for s in data/scenarios/*.toml; do
  name=$(basename "$s" .toml)
  for integrator in rk4 arkode; do
    "$td" fly "$s" --integrator "$integrator" -o "$out/flights/${name}_${integrator}.h5" \
      --csv "$out/flights/${name}_${integrator}.csv" > "$out/flights/${name}_${integrator}.txt"
  done
done
# The booster descent on the HDF5 database built above (the vehicle file names the CSV).
"$td" fly data/scenarios/booster_base_first_descent.toml --aero-db "$out/aero/booster_full.h5" \
  -o "$out/flights/booster_descent_db.h5" > "$out/flights/booster_descent_db.txt"

echo "== missions: the nominal drone-ship and return-to-launch-site flights, liftoff to touchdown" >&2
for mission in asds rtls; do
  "$td" fly "data/missions/$mission.toml" -o "$out/flights/mission_$mission.h5" --json "$out/flights/mission_$mission.json" \
    --czml "$out/replays/mission_$mission.czml" -v | tee "$out/flights/mission_$mission.txt"
done

echo "== replays: CZML for the viewer" >&2
"$td" czml "$out/flights/booster_descent_db.h5" -o "$out/replays/booster_descent.czml"
"$td" czml "$out/flights/sphere_drop_rk4.h5" -o "$out/replays/sphere_drop.czml"
"$td" env --lat-deg 28.5619 --lon-deg -80.5772 --alt-m 0 --json > "$out/env_slc40.json"

echo "== campaign: data/campaigns/default.toml, $runs runs on $(nproc) cores" >&2
# Run from the repository root: the results file records the campaign path relative to here,
# which is where replay finds it again.
"$td" campaign data/campaigns/default.toml --runs "$runs" --progress log -o "$out/campaign/results.h5" \
  > "$out/campaign/campaign.txt"
cat "$out/campaign/campaign.txt"

echo "== report: statistics and plots" >&2
scripts/setup_viewer.sh  # the pinned plotting library (and the viewer's packages), when missing
"$td" report "$out/campaign/results.h5" -o "$out/report" | tee "$out/report/report.txt"

echo "== replay: the worst runs by miss distance, checked against their campaign records" >&2
"$td" replay "$out/campaign/results.h5" --worst 3 --by miss -o "$out/replays" | tee "$out/campaign/replay.txt"

echo "== done" >&2
echo "aero databases:   $out/aero/booster_full.h5, $out/aero/thesis_cfd.h5"
echo "flights:          $out/flights/ ($(ls "$out/flights"/*.h5 | wc -l) trajectories, HDF5 and CSV; missions: mission_*.json)"
echo "environment:      $out/env_slc40.json"
echo "campaign:         $out/campaign/results.h5 ($runs runs; $out/campaign/campaign.txt)"
echo "report:           $out/report/report.html (open it in a browser; statistics in $out/report/summary.json)"
echo "replays:          $out/replays/ (worst runs listed in $out/replays/replays.json)"
echo "viewer:           $td view $out/replays   (then open the printed http://127.0.0.1 URL)"
