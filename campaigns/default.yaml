# The default evaluation campaign: `fdi-expert evaluate campaigns/default.yaml`.
# Data come from an engine the knowledge base was not built on ("unseen": the reference with
# seeded changes to its fuel map, breathing, efficiency, temperatures and pipes; another engine
# at each seed); the model used for diagnosis is first identified on that engine's healthy bench
# data, as on board. Five seeds, none of them the calibration seed of knowledge/expert.yaml
# (campaigns/calibration.yaml, seed 1).
schema_version: 1
kind: fdi-expert-campaign
name: default
seeds: [3, 11, 19, 27, 35]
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
