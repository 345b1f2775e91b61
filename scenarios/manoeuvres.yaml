# A healthy engine manoeuvring: load steps, fast ramps and a slow propeller sweep. Used to
# check that transients of speed or rack raise no alarm (tests/test_monitor.py).
schema_version: 1
kind: fdi-expert-scenario
name: manoeuvres
seed: 4
dt_s: 1.0
profile:
  - {hold: 300, engine_speed: 1200, propeller_law: true}
  - {ramp: 20, engine_speed: 1700, propeller_law: true}
  - {hold: 300, engine_speed: 1700, propeller_law: true}
  - {ramp: 5, engine_speed: 1700, rack_position: 60}
  - {hold: 300, engine_speed: 1700, rack_position: 60}
  - {ramp: 30, engine_speed: 1000, propeller_law: true}
  - {hold: 300, engine_speed: 1000, propeller_law: true}
  - {propeller_sweep: 900, from_speed: 1000, to_speed: 1800}
  - {hold: 300, engine_speed: 1800, propeller_law: true}
  - {ramp: 10, engine_speed: 1400, propeller_law: true}
  - {hold: 600, engine_speed: 1400, propeller_law: true}
noise: true
lag: true
