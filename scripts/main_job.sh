#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The main job (`make mission`): fly DE1 to 400 m, hover, surface, through all the nodes,
# recorded to a bag; analyse the bag; print where everything is. Run from the repository
# root with scripts/env.sh sourced. Output: out/mission/.
set -euo pipefail
out=out/mission
rm -rf "$out"
mkdir -p "$out"
echo "DE1 mission through sim_node, controller_node, pump_driver_node, supervisor_node" \
     "(recorded by recorder_node):" >&2
vbs mission --config config/de1.yaml --out "$out" --json >"$out/summary.json"
echo "analysing the bag:" >&2
vbs analyze "$out/bag" --out "$out/analysis" --json >"$out/analysis.json"
python - "$out" <<'PY'
import json
import sys
from pathlib import Path

out = Path(sys.argv[1])
run = json.loads((out / 'summary.json').read_text())
bag = json.loads((out / 'analysis.json').read_text())
recorded = sum(run['messages_recorded'].values())
published = sum(run['messages_published'].values())
print(f"\nDE1 mission, {run['controller'].upper()} on {run['sensors']} sensors,"
      f" target {run['target_depth_m']:g} m:"
      f" {'completed' if run['completed'] else 'NOT completed'} ({run['final_phase']})")
rows = [('max depth', run['max_depth_m'], 'm'), ('overshoot', run['overshoot_m'], 'm'),
        ('steady-state error', run['steady_state_error_m'], 'm'),
        ('time to target', run['time_to_target_s'], 's'),
        ('max heave velocity', run['max_heave_velocity_mps'], 'm/s'),
        ('max |pitch|', run['max_abs_pitch_deg'], 'deg'), ('energy', run['energy_wh'], 'Wh'),
        ('sim time', run['sim_time_s'], 's'), ('wall time', run['wall_time_s'], 's'),
        ('real-time factor', run['real_time_factor'], 'x')]
for name, value, unit in rows:
    print(f'  {name:20s} {value:10.3f} {unit}')
print('  phases               ' + ', '.join(f"{p['phase']} @ {p['t_start_s']:g} s"
                                          for p in run['phases']))
same = all(bag[k] == run[k] for k in ('max_depth_m', 'overshoot_m', 'steady_state_error_m',
                                      'energy_wh', 'phases'))
print(f'  recorded {recorded} of {published} messages published; the analysis of the bag '
      f"{'gives the same figures' if same else 'DIFFERS from the run'}")
print(f"\n  bag:      {run['bag']}")
figures = ', '.join(str(p) for p in sorted(out.glob('*.png')))
print(f'  figures:  {figures} (from the bag: {out}/analysis/)')
print(f'  data:     {out}/summary.json, {out}/analysis.json, {out}/trajectory.csv')
PY
