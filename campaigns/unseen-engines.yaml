# Engines nobody tuned on: at each seed an engine of other physics drawn from the ranges of
# docs/engines.md (fuel map, boost law, breathing, efficiency, heat loss, probe offsets and time
# constants, low-pressure circuit, the wander of its temperatures), identified from healthy data
# of each of the three shapes ships keep (1 Hz holds, a logbook of settled rows 10 min apart,
# historian 1-min means), with and without the charge-air channels. Measures the targets of
# issue #19: healthy monitor time in fault on holds and a voyage, the bench replay with a gap
# and a stop, units mistakes, snapshot false alarms (monitor runs with faults in other
# conditions and troubleshooting are measured by real-engines.yaml).
#   fdi-expert evaluate shipped:campaigns/unseen-engines.yaml
schema_version: 1
kind: fdi-expert-campaign
name: unseen-engines
seeds: [3, 11, 19, 27, 35]
truth: unseen-physics
identify: true
kb_from_model: true
charge_air: [true, false]
fluctuation: true
identification:
  shape: [holds, logbook, historian]
  rows: 600
  hold_s: 60
  intake_spread_K: 2
  logbook_every_s: 600
  historian_mean_s: 60
  historian_hold_s: 900
snapshots:
  healthy: 1000
  per_variant: 5
  severities: [0.04, 0.08, 0.12]
  speed: [900, 1800]
  load_band: [0.9, 1.1]
  intake_offset_K: [-4, 0, 4]
  faulty_offsets: true
  sensor_drift_K: [20, 40]
  per_sensor: 3
  power_drop: 0.05
  pairs: {per_pair: 50, severity: [0.08, 0.30]}   # two faults at once (#20)
units: {snapshots: 30, mistakes: [kelvin, fahrenheit, offset, kPa]}
series: {runs_per_fault: 1, duration_s: 900, onset_s: 300, severities: [0.04, 0.08]}
long_runs:
  holds: {points: 18, hold_s: 900}
  voyage: {duration_s: 28800, intake_drift_K: 4}
  bench: true
