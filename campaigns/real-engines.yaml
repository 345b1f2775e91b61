# Diagnosis as on board, on engines whose physics differ from the paper's model
# (docs/engines.md): each engine's model is identified from 600 of its own healthy rows,
# its knowledge base built from that model (kb build --model), with and without the
# charge-air channels; then snapshots (faults 4-12 %, intake air +-4 K from identification),
# monitor runs with faults, 4.8 h of holds at 18 points, an 8 h voyage with the intake air
# drifting +-4 K, the paper's bench test replayed, rough faults and a power drop alone;
# simulated troubleshooting sessions on the flagged snapshots.
#   fdi-expert evaluate shipped:campaigns/real-engines.yaml
schema_version: 1
kind: fdi-expert-campaign
name: real-engines
seed: 3
truth: [physics-a, physics-b]
identify: true
kb_from_model: true
charge_air: [true, false]
identification: {rows: 600, hold_s: 60, intake_spread_K: 2}
snapshots:
  healthy: 1000
  per_variant: 10
  severities: [0.04, 0.08, 0.12]
  speed: [900, 1800]
  load_band: [0.9, 1.1]
  intake_offset_K: [-4, 0, 4]
  sensor_drift_K: [20, 40]
  per_sensor: 5
  power_drop: 0.05
series:
  runs_per_fault: 2
  duration_s: 900
  onset_s: 300
  severities: [0.04, 0.08]
long_runs:
  holds: {points: 18, hold_s: 900}
  voyage: {duration_s: 28800, intake_drift_K: 4}
  bench: true
troubleshooting: {cases: 300, sessions: 1, stop_at: 0.95}
