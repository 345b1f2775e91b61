# Two faults at once: the fuel filter clogging 8 % from 400 s, then cylinder 2 injecting 5 %
# less from 1200 s while the filter stays clogged; a hold at 1500 rpm on the propeller law.
# What a filter that clogs for weeks looks like when another fault comes (issue #20):
#   fdi-expert simulate shipped:scenarios/clog-then-injector.yaml --out two.csv
#   fdi-expert monitor two.csv
schema_version: 1
kind: fdi-expert-scenario
name: clog-then-injector
seed: 20
dt_s: 1.0
profile:
  - {hold: 2400, engine_speed: 1500, propeller_law: true}
faults:
  - {fault: F3, onset: 400, severity: 0.08, ramp_s: 60}
  - {fault: F1, cylinder: 2, direction: decrease, onset: 1200, severity: 0.05, ramp_s: 30}
noise: true
lag: true
