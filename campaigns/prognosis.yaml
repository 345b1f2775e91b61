# How soon (issue #21): slowly growing faults over weeks of service on engines of other physics
# nobody tuned on (physics-a, and at each seed an engine drawn from the ranges of
# docs/engines.md), each identified from its own healthy data of the three shapes ships keep
# (1 Hz holds, a logbook of settled rows 10 min apart, historian 1-min means). In each history
# one fault grows steadily from zero (the filter clog to 30 % of its flow diameter, the lift
# pump to 20 % of its delivery, in 24 days of 18 h running; 10 s rows, none while stopped, holds
# of 1-3 h joined by slow ramps); the monitor runs over 16 days and prognose on the history up
# to days 8, 12 and 16 predicts the running hours left to the knowledge base's limit, scored
# against the truth engine's own. A healthy 12-day history: anything due within 2000 h?
#   fdi-expert evaluate shipped:campaigns/prognosis.yaml      # about 15 minutes on 2 cores
schema_version: 1
kind: fdi-expert-campaign
name: prognosis
seeds: [3, 11, 19, 27, 35]
truth: [physics-a, unseen-physics]
identify: true
kb_from_model: true
charge_air: [true]
fluctuation: true
identification:
  shape: [holds, logbook, historian]
  rows: 600
  hold_s: 60
  intake_spread_K: 2
  logbook_every_s: 600
  historian_mean_s: 60
  historian_hold_s: 900
prognosis:
  days: 16
  at_days: [8, 12, 16]
  hours_per_day: 18
  grows_to: {F3: 0.30, F4: 0.20}
  over_days: 24
  healthy_days: 12
  horizon_h: 2000
