# The campaign knowledge/expert.yaml's membership threshold (threshold_z) and false-alarm leak
# were calibrated on: campaigns/default.yaml as it was then, at seed 1. Kept to recalibrate
# against; never used for the figures (fdi-expert evaluate notes a campaign that runs seed 1,
# docs/evaluation.md section 8).
#   fdi-expert evaluate shipped:campaigns/calibration.yaml
schema_version: 1
kind: fdi-expert-campaign
name: calibration
seed: 1
truth: unseen
identify: true
identification: {rows: 9600, hold_s: 120}
snapshots:
  healthy: 3000
  per_variant: 20
  severities: [0.03, 0.05, 0.10]
  speed: [900, 1800]
  load_band: [0.9, 1.1]
series:
  runs_per_fault: 5
  duration_s: 600
  onset_s: 200
  severities: [0.03, 0.05]
