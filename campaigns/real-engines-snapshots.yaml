# The snapshots of real-engines.yaml alone, at its five seeds: for measuring knowledge-base edits.
#   fdi-expert evaluate shipped:campaigns/real-engines-snapshots.yaml --compare my-expert.yaml
schema_version: 1
kind: fdi-expert-campaign
name: real-engines-snapshots
seeds: [3, 11, 19, 27, 35]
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
  faulty_offsets: true
  power_drop: 0.05
