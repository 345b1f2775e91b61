# Diagnosis as on board, on engines whose physics differ from the paper's model
# (docs/engines.md), their exhaust temperatures wandering as a ship's do: each engine's model
# is identified from 600 of its own healthy rows (1 Hz holds), its knowledge base built from
# that model (kb build --model), with and without the charge-air channels; then snapshots
# (faults 4-12 % at the intake air of identification and +-4 K from it), snapshots logged in
# wrong units, monitor runs with faults (on a hold, on a slow manoeuvre, with the intake air
# 4 K warmer), 4.8 h of holds at 18 points, an 8 h voyage with the intake air drifting +-4 K,
# the paper's bench test replayed (also with a 5 s gap and a 60 s stop during the rough clog),
# rough faults and a power drop alone; simulated troubleshooting sessions on the flagged
# snapshots, the checks the physics decides read from the engine. Every configuration at five
# seeds (none the calibration seed 1); the report gives each figure's mean and range.
#   fdi-expert evaluate shipped:campaigns/real-engines.yaml
schema_version: 1
kind: fdi-expert-campaign
name: real-engines
seeds: [3, 11, 19, 27, 35]
truth: [physics-a, physics-b]
identify: true
kb_from_model: true
charge_air: [true, false]
fluctuation: true
identification: {shape: holds, rows: 600, hold_s: 60, intake_spread_K: 2}
snapshots:
  healthy: 1000
  per_variant: 10
  severities: [0.04, 0.08, 0.12]
  speed: [900, 1800]
  load_band: [0.9, 1.1]
  intake_offset_K: [-4, 0, 4]
  faulty_offsets: true
  sensor_drift_K: [20, 40]
  per_sensor: 5
  power_drop: 0.05
  pairs: {per_pair: 50, severity: [0.08, 0.30]}   # two faults at once (#20)
units: {snapshots: 30, mistakes: [kelvin, fahrenheit, offset, kPa]}
series:
  runs_per_fault: 2
  duration_s: 900
  onset_s: 300
  severities: [0.04, 0.08]
  profiles: [hold, manoeuvre]
  intake_offset_K: [0, 4]
long_runs:
  holds: {points: 18, hold_s: 900}
  voyage: {duration_s: 28800, intake_drift_K: 4}
  bench: true
troubleshooting: {cases: 300, sessions: 1, stop_at: 0.95, outcomes: physics}
