# The paper's bench experiment (§IV.C): filter clogging (F3) and a fuel leak (F6) on a running
# engine. Severities are fractions of the parameter (0.05 = 5 % smaller filter diameter).
# The paper does not give the operating point or the fault sizes: the engine holds 1500 rpm on
# the propeller law, the soft faults are sized to be hard to see in the noise, the rough ones not.
schema_version: 1
kind: fdi-expert-scenario
name: paper-bench
seed: 2595
dt_s: 1.0
profile:
  - {hold: 3800, engine_speed: 1500, propeller_law: true}
faults:
  - {fault: F3, onset: 950, end: 1640, severity: 0.02}    # soft clogging
  - {fault: F3, onset: 1640, end: 2200, severity: 0.08}   # rough clogging
  - {fault: F6, onset: 2595, end: 3190, severity: 0.01}   # small leak
  - {fault: F6, onset: 3190, severity: 0.05}              # rough leak
noise: true
lag: true
