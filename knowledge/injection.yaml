# Built by 'fdi-expert kb build' from the signature table of the model and the
# expert layer expert.yaml. Do not edit: edit the expert layer, rebuild.
schema_version: 1
kind: fdi-expert-knowledge-base
name: injection
description: Faults of the fuel injection system (paper, §IV) and their symptoms on the standard sensors.
  Built by 'fdi-expert kb build'; edit knowledge/expert.yaml, not this file.
channels:
- engine_power
- fuel_filter_inlet_pressure
- pump_inlet_pressure
- exhaust_temp_cyl1
- exhaust_temp_cyl2
- exhaust_temp_cyl3
- exhaust_temp_cyl4
- exhaust_temp_cyl5
- exhaust_temp_cyl6
- turbine_inlet_temp_flywheel
- turbine_inlet_temp_gear
false_alarm:
  default: 0.0005
membership:
  threshold_z: 1.5
  slope: 2.5
faults:
- id: F1
  name: faulty injector
  prior: 0.02
  variants:
  - id: F1.cyl1.increase
    detail:
      cylinder: 1
      direction: increase
    symptoms:
      engine_power:
        direction: increase
        strength: 0.428
      exhaust_temp_cyl1:
        direction: increase
        strength: 0.95
      turbine_inlet_temp_flywheel:
        direction: increase
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f1 +1 %, ω +1 %
      sensitivity_per_percent:
        engine_power: 0.2239
        exhaust_temp_cyl1: 1.2237
        turbine_inlet_temp_flywheel: 0.4067
    weight: 0.083333333333
  - id: F1.cyl1.decrease
    detail:
      cylinder: 1
      direction: decrease
    symptoms:
      engine_power:
        direction: decrease
        strength: 0.398
      exhaust_temp_cyl1:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_flywheel:
        direction: decrease
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f1 -1 %, ω -1 %
      sensitivity_per_percent:
        engine_power: -0.2106
        exhaust_temp_cyl1: -1.2404
        turbine_inlet_temp_flywheel: -0.4101
    weight: 0.083333333333
  - id: F1.cyl2.increase
    detail:
      cylinder: 2
      direction: increase
    symptoms:
      engine_power:
        direction: increase
        strength: 0.428
      exhaust_temp_cyl2:
        direction: increase
        strength: 0.95
      turbine_inlet_temp_flywheel:
        direction: increase
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f2 +1 %, ω +1 %
      sensitivity_per_percent:
        engine_power: 0.2239
        exhaust_temp_cyl2: 1.2154
        turbine_inlet_temp_flywheel: 0.4067
    weight: 0.083333333333
  - id: F1.cyl2.decrease
    detail:
      cylinder: 2
      direction: decrease
    symptoms:
      engine_power:
        direction: decrease
        strength: 0.398
      exhaust_temp_cyl2:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_flywheel:
        direction: decrease
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f2 -1 %, ω -1 %
      sensitivity_per_percent:
        engine_power: -0.2106
        exhaust_temp_cyl2: -1.232
        turbine_inlet_temp_flywheel: -0.4101
    weight: 0.083333333333
  - id: F1.cyl3.increase
    detail:
      cylinder: 3
      direction: increase
    symptoms:
      engine_power:
        direction: increase
        strength: 0.428
      exhaust_temp_cyl3:
        direction: increase
        strength: 0.95
      turbine_inlet_temp_flywheel:
        direction: increase
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f3 +1 %, ω +1 %
      sensitivity_per_percent:
        engine_power: 0.2239
        exhaust_temp_cyl3: 1.2247
        turbine_inlet_temp_flywheel: 0.4067
    weight: 0.083333333333
  - id: F1.cyl3.decrease
    detail:
      cylinder: 3
      direction: decrease
    symptoms:
      engine_power:
        direction: decrease
        strength: 0.398
      exhaust_temp_cyl3:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_flywheel:
        direction: decrease
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f3 -1 %, ω -1 %
      sensitivity_per_percent:
        engine_power: -0.2106
        exhaust_temp_cyl3: -1.2414
        turbine_inlet_temp_flywheel: -0.4101
    weight: 0.083333333333
  - id: F1.cyl4.increase
    detail:
      cylinder: 4
      direction: increase
    symptoms:
      engine_power:
        direction: increase
        strength: 0.428
      exhaust_temp_cyl4:
        direction: increase
        strength: 0.95
      turbine_inlet_temp_gear:
        direction: increase
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f4 +1 %, ω +1 %
      sensitivity_per_percent:
        engine_power: 0.2239
        exhaust_temp_cyl4: 1.2116
        turbine_inlet_temp_gear: 0.4082
    weight: 0.083333333333
  - id: F1.cyl4.decrease
    detail:
      cylinder: 4
      direction: decrease
    symptoms:
      engine_power:
        direction: decrease
        strength: 0.398
      exhaust_temp_cyl4:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_gear:
        direction: decrease
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f4 -1 %, ω -1 %
      sensitivity_per_percent:
        engine_power: -0.2106
        exhaust_temp_cyl4: -1.2281
        turbine_inlet_temp_gear: -0.4116
    weight: 0.083333333333
  - id: F1.cyl5.increase
    detail:
      cylinder: 5
      direction: increase
    symptoms:
      engine_power:
        direction: increase
        strength: 0.428
      exhaust_temp_cyl5:
        direction: increase
        strength: 0.95
      turbine_inlet_temp_gear:
        direction: increase
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f5 +1 %, ω +1 %
      sensitivity_per_percent:
        engine_power: 0.2239
        exhaust_temp_cyl5: 1.2255
        turbine_inlet_temp_gear: 0.4082
    weight: 0.083333333333
  - id: F1.cyl5.decrease
    detail:
      cylinder: 5
      direction: decrease
    symptoms:
      engine_power:
        direction: decrease
        strength: 0.398
      exhaust_temp_cyl5:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_gear:
        direction: decrease
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f5 -1 %, ω -1 %
      sensitivity_per_percent:
        engine_power: -0.2106
        exhaust_temp_cyl5: -1.2422
        turbine_inlet_temp_gear: -0.4116
    weight: 0.083333333333
  - id: F1.cyl6.increase
    detail:
      cylinder: 6
      direction: increase
    symptoms:
      engine_power:
        direction: increase
        strength: 0.428
      exhaust_temp_cyl6:
        direction: increase
        strength: 0.95
      turbine_inlet_temp_gear:
        direction: increase
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f6 +1 %, ω +1 %
      sensitivity_per_percent:
        engine_power: 0.2239
        exhaust_temp_cyl6: 1.2192
        turbine_inlet_temp_gear: 0.4082
    weight: 0.083333333333
  - id: F1.cyl6.decrease
    detail:
      cylinder: 6
      direction: decrease
    symptoms:
      engine_power:
        direction: decrease
        strength: 0.398
      exhaust_temp_cyl6:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_gear:
        direction: decrease
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f6 -1 %, ω -1 %
      sensitivity_per_percent:
        engine_power: -0.2106
        exhaust_temp_cyl6: -1.2358
        turbine_inlet_temp_gear: -0.4116
    weight: 0.083333333333
  description: An injector that does not inject correctly (leaking, partly or fully clogged nozzle).
  check_first: Compare the cylinder's exhaust temperature with its neighbours; pull and pop-test that
    cylinder's injector.
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-12'
    reason: Prior from service experience on medium-speed marine Diesels (injectors are the most frequent
      fuel-system repair); the check is the usual shop procedure.
  limit:
    indicator: severity
    value: 0.1
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-22'
      reason: A cylinder's fuel off by 10 % either way is the usual injector overhaul trigger (pop test
        and nozzle change).
- id: F2
  name: fuel contamination
  prior: 0.01
  variants:
  - id: F2.viscosity_up
    detail:
      mode: viscosity_up
    symptoms:
      fuel_filter_inlet_pressure:
        direction: increase
        strength: 0.3
      pump_inlet_pressure:
        direction: increase
        strength: 0.3
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: μ_c +1 %
      sensitivity_per_percent:
        fuel_filter_inlet_pressure: 0.1722
        pump_inlet_pressure: 0.139
    weight: 0.2
  - id: F2.viscosity_down
    detail:
      mode: viscosity_down
    symptoms:
      fuel_filter_inlet_pressure:
        direction: decrease
        strength: 0.3
      pump_inlet_pressure:
        direction: decrease
        strength: 0.3
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: μ_c -1 %
      sensitivity_per_percent:
        fuel_filter_inlet_pressure: -0.1735
        pump_inlet_pressure: -0.14
    weight: 0.2
  - id: F2.density_up
    detail:
      mode: density_up
    symptoms:
      fuel_filter_inlet_pressure:
        direction: increase
        strength: 0.865
      pump_inlet_pressure:
        direction: increase
        strength: 0.726
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: ρ_c +1 %
      sensitivity_per_percent:
        fuel_filter_inlet_pressure: 0.5179
        pump_inlet_pressure: 0.4179
    weight: 0.2
  - id: F2.density_down
    detail:
      mode: density_down
    symptoms:
      fuel_filter_inlet_pressure:
        direction: decrease
        strength: 0.866
      pump_inlet_pressure:
        direction: decrease
        strength: 0.727
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: ρ_c -1 %
      sensitivity_per_percent:
        fuel_filter_inlet_pressure: -0.5192
        pump_inlet_pressure: -0.4189
    weight: 0.2
  - id: F2.lhv_down
    detail:
      mode: lhv_down
    symptoms:
      engine_power:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl1:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl2:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl3:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl4:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl5:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl6:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_flywheel:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_gear:
        direction: decrease
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: LHV -1 %, ω -1 %
      sensitivity_per_percent:
        engine_power: -2.2086
        exhaust_temp_cyl1: -1.2404
        exhaust_temp_cyl2: -1.232
        exhaust_temp_cyl3: -1.2414
        exhaust_temp_cyl4: -1.2281
        exhaust_temp_cyl5: -1.2422
        exhaust_temp_cyl6: -1.2358
        turbine_inlet_temp_flywheel: -1.2336
        turbine_inlet_temp_gear: -1.2381
    weight: 0.2
  description: Foreign matter in the fuel (water, air, soot) changing its viscosity, density or heating
    value.
  check_first: Drain the water separator and take a fuel sample; check the day tank for water.
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-12'
    reason: Water and air in the fuel are common after bunkering; the separator drain and a sample are
      the first, cheapest checks.
  limit:
    indicator: severity
    value: 0.1
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-22'
      reason: Team default, for the operator to set from the fuel specification. A fuel whose viscosity,
        density or heating value is 10 % off is treated as off-spec here.
- id: F3
  name: clogged fuel filter
  prior: 0.02
  variants:
  - id: F3
    detail: {}
    symptoms:
      fuel_filter_inlet_pressure:
        direction: increase
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: D_c1 -1 %
      sensitivity_per_percent:
        fuel_filter_inlet_pressure: 0.6511
    weight: 1.0
  description: Deposits reduce the flow area of the fuel filter.
  check_first: Read the filter differential pressure; change the filter element (at 0.8-1.0 bar).
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-12'
    reason: Filter clogging is as frequent as injector faults on engines whose fuel is not centrifuged;
      the differential pressure reading decides it.
  limit:
    indicator: filter_dp_rated
    value: 0.8
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-22'
      reason: Filter elements are changed at 0.8-1.0 bar differential pressure judged at a reference load
        (0.03-0.20 bar on a clean element); the lower end, so the change is planned before the pump gallery
        starves.
- id: F4
  name: defective lift pump
  prior: 0.005
  variants:
  - id: F4
    detail: {}
    symptoms:
      engine_power:
        direction: decrease
        strength: 0.95
      fuel_filter_inlet_pressure:
        direction: decrease
        strength: 0.95
      pump_inlet_pressure:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl1:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl2:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl3:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl4:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl5:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl6:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_flywheel:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_gear:
        direction: decrease
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f -1 %, D_carb -1 %
      sensitivity_per_percent:
        engine_power: -1.3178
        fuel_filter_inlet_pressure: -1.2053
        pump_inlet_pressure: -0.9726
        exhaust_temp_cyl1: -1.2368
        exhaust_temp_cyl2: -1.2284
        exhaust_temp_cyl3: -1.2379
        exhaust_temp_cyl4: -1.2246
        exhaust_temp_cyl5: -1.2386
        exhaust_temp_cyl6: -1.2323
        turbine_inlet_temp_flywheel: -1.23
        turbine_inlet_temp_gear: -1.2345
    weight: 1.0
  description: The lift (feed) pump cannot deliver the flow needed.
  check_first: Check the lift pump delivery and the suction side (strainer, tank valve, air leaks).
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-12'
    reason: A worn lift pump is rarer than clogging; delivery is checked before the suction side.
  limit:
    indicator: supply_drop_rated
    value: 0.2
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-24'
      reason: Team default, for the operator to set. A feed pump is judged by its delivery pressure at
        a reference load; 0.2 bar below its healthy value at the rated point (about 1.7 bar healthy there
        on the shipped model) it is overhauled before the gallery pressure falls below the injection pump's
        need. On the shipped model that is 14 % of the delivery lost; the pressure, not the delivery,
        is what the engine's sensors read.
- id: F5
  name: defective injection pump
  prior: 0.005
  variants:
  - id: F5
    detail: {}
    symptoms:
      engine_power:
        direction: decrease
        strength: 0.95
      fuel_filter_inlet_pressure:
        direction: decrease
        strength: 0.95
      pump_inlet_pressure:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl1:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl2:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl3:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl4:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl5:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl6:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_flywheel:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_gear:
        direction: decrease
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f -1 %, D_carb -1 %
      sensitivity_per_percent:
        engine_power: -1.3178
        fuel_filter_inlet_pressure: -1.2053
        pump_inlet_pressure: -0.9726
        exhaust_temp_cyl1: -1.2368
        exhaust_temp_cyl2: -1.2284
        exhaust_temp_cyl3: -1.2379
        exhaust_temp_cyl4: -1.2246
        exhaust_temp_cyl5: -1.2386
        exhaust_temp_cyl6: -1.2323
        turbine_inlet_temp_flywheel: -1.23
        turbine_inlet_temp_gear: -1.2345
    weight: 1.0
  description: The injection pump cannot deliver the flow needed.
  check_first: Check the injection pump's delivery and rack linkage; call the pump specialist.
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-12'
    reason: Injection pump wear is the rarest of the three flow faults and the most expensive to check.
  limit:
    indicator: severity
    value: 0.1
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-22'
      reason: Team default, for the operator to set. An injection pump 10 % short of delivery goes to
        the pump specialist.
- id: F6
  name: fuel leak
  prior: 0.01
  variants:
  - id: F6
    detail: {}
    symptoms:
      engine_power:
        direction: decrease
        strength: 0.95
      fuel_filter_inlet_pressure:
        direction: decrease
        strength: 0.95
      pump_inlet_pressure:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl1:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl2:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl3:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl4:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl5:
        direction: decrease
        strength: 0.95
      exhaust_temp_cyl6:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_flywheel:
        direction: decrease
        strength: 0.95
      turbine_inlet_temp_gear:
        direction: decrease
        strength: 0.95
    provenance:
      source: simulated
      model: reference-engine
      model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
      variation: m_f -1 %, D_carb -1 %
      sensitivity_per_percent:
        engine_power: -1.3178
        fuel_filter_inlet_pressure: -1.2053
        pump_inlet_pressure: -0.9726
        exhaust_temp_cyl1: -1.2368
        exhaust_temp_cyl2: -1.2284
        exhaust_temp_cyl3: -1.2379
        exhaust_temp_cyl4: -1.2246
        exhaust_temp_cyl5: -1.2386
        exhaust_temp_cyl6: -1.2323
        turbine_inlet_temp_flywheel: -1.23
        turbine_inlet_temp_gear: -1.2345
    weight: 1.0
  description: Fuel escapes the circuit (cracked line, aged seal).
  check_first: Walk the fuel lines for wet spots and drips; check the leak-off return.
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-12'
    reason: Leaks from cracked lines and aged seals are found by walking the lines.
  limit:
    indicator: severity
    value: 0.05
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-22'
      reason: Team default, for the operator to set. A leak of 5 % of the fuel flow is repaired at the
        next stop (a fire risk at any size).
- id: S1
  name: thermocouple drift
  kind: sensor
  prior: 0.02
  description: One exhaust or turbine-inlet thermocouple drifts (ageing, a loose junction); the engine
    is healthy. Dead thermocouples (reading ambient), J1939 error codes, frozen and spiking channels are
    caught by sensor validation before inference and never reach the network.
  check_first: Compare the channel with a hand-held pyrometer on the same exhaust branch; check the connector,
    then replace the thermocouple.
  variants:
  - id: S1.cyl1.increase
    detail:
      channel: exhaust_temp_cyl1
      direction: increase
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl1:
        direction: increase
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.cyl1.decrease
    detail:
      channel: exhaust_temp_cyl1
      direction: decrease
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl1:
        direction: decrease
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.cyl2.increase
    detail:
      channel: exhaust_temp_cyl2
      direction: increase
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl2:
        direction: increase
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.cyl2.decrease
    detail:
      channel: exhaust_temp_cyl2
      direction: decrease
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl2:
        direction: decrease
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.cyl3.increase
    detail:
      channel: exhaust_temp_cyl3
      direction: increase
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl3:
        direction: increase
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.cyl3.decrease
    detail:
      channel: exhaust_temp_cyl3
      direction: decrease
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl3:
        direction: decrease
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.cyl4.increase
    detail:
      channel: exhaust_temp_cyl4
      direction: increase
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl4:
        direction: increase
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.cyl4.decrease
    detail:
      channel: exhaust_temp_cyl4
      direction: decrease
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl4:
        direction: decrease
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.cyl5.increase
    detail:
      channel: exhaust_temp_cyl5
      direction: increase
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl5:
        direction: increase
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.cyl5.decrease
    detail:
      channel: exhaust_temp_cyl5
      direction: decrease
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl5:
        direction: decrease
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.cyl6.increase
    detail:
      channel: exhaust_temp_cyl6
      direction: increase
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl6:
        direction: increase
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.cyl6.decrease
    detail:
      channel: exhaust_temp_cyl6
      direction: decrease
    weight: 0.0625
    symptoms:
      exhaust_temp_cyl6:
        direction: decrease
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.turbine_flywheel.increase
    detail:
      channel: turbine_inlet_temp_flywheel
      direction: increase
    weight: 0.0625
    symptoms:
      turbine_inlet_temp_flywheel:
        direction: increase
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.turbine_flywheel.decrease
    detail:
      channel: turbine_inlet_temp_flywheel
      direction: decrease
    weight: 0.0625
    symptoms:
      turbine_inlet_temp_flywheel:
        direction: decrease
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.turbine_gear.increase
    detail:
      channel: turbine_inlet_temp_gear
      direction: increase
    weight: 0.0625
    symptoms:
      turbine_inlet_temp_gear:
        direction: increase
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
  - id: S1.turbine_gear.decrease
    detail:
      channel: turbine_inlet_temp_gear
      direction: decrease
    weight: 0.0625
    symptoms:
      turbine_inlet_temp_gear:
        direction: decrease
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-12'
      reason: A thermocouple drifts on its own channel only; nothing else on the engine changes, while
        a faulty injector also moves its bank's turbine inlet and the power.
- id: C1
  name: intake air differs from identification
  kind: condition
  prior: 0.05
  description: 'The charge air (intake) is warmer or colder than when the model was identified: another
    sea-water or engine-room temperature, a fouled or very clean charge-air cooler. Every exhaust and
    turbine-inlet temperature moves together, while power and fuel pressures stay where they are: a change
    of operating conditions, not an injection fault.'
  check_first: Compare the charge-air temperature (or the sea-water and engine-room temperatures) with
    those of the healthy data the model was identified on; log charge_air_pressure and charge_air_temp
    and identify the model with them.
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: Eq. (10) adds the charge-air temperature to every exhaust temperature, and the air density
      sets the air/fuel ratio of eq. (9); a few kelvin of intake air move all eight temperatures by a
      few kelvin, the fuel pressures not at all and the power by a fraction of a percent (engine-facts
      note 10; ISO 3046-1 corrects engine performance to reference conditions for the same reason).
  variants:
  - id: C1.warmer
    detail:
      direction: increase
    weight: 0.5
    symptoms:
      exhaust_temp_cyl1:
        direction: increase
        strength: 0.9
      exhaust_temp_cyl2:
        direction: increase
        strength: 0.9
      exhaust_temp_cyl3:
        direction: increase
        strength: 0.9
      exhaust_temp_cyl4:
        direction: increase
        strength: 0.9
      exhaust_temp_cyl5:
        direction: increase
        strength: 0.9
      exhaust_temp_cyl6:
        direction: increase
        strength: 0.9
      turbine_inlet_temp_flywheel:
        direction: increase
        strength: 0.9
      turbine_inlet_temp_gear:
        direction: increase
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-13'
      reason: Warmer (colder) charge air moves every exhaust and turbine-inlet temperature up (down) together,
        with power and fuel pressures unchanged; a single temperature moving is a thermocouple (S1) or
        an injector (F1).
  - id: C1.colder
    detail:
      direction: decrease
    weight: 0.5
    symptoms:
      exhaust_temp_cyl1:
        direction: decrease
        strength: 0.9
      exhaust_temp_cyl2:
        direction: decrease
        strength: 0.9
      exhaust_temp_cyl3:
        direction: decrease
        strength: 0.9
      exhaust_temp_cyl4:
        direction: decrease
        strength: 0.9
      exhaust_temp_cyl5:
        direction: decrease
        strength: 0.9
      exhaust_temp_cyl6:
        direction: decrease
        strength: 0.9
      turbine_inlet_temp_flywheel:
        direction: decrease
        strength: 0.9
      turbine_inlet_temp_gear:
        direction: decrease
        strength: 0.9
    provenance:
      source: expert
      author: fdi-expert founding team
      date: '2026-12-13'
      reason: Warmer (colder) charge air moves every exhaust and turbine-inlet temperature up (down) together,
        with power and fuel pressures unchanged; a single temperature moving is a thermocouple (S1) or
        an injector (F1).
provenance:
  model: reference-engine
  model_sha256: fb54fceb3668e387534a40929f3c4f5c9980b78bc723410ef42c8b03ba4a736e
  tool: fdi-expert kb build
candidate_sensors:
- id: fuel_flow
  description: Fuel flow meter on the supply line, upstream of the lift pump (kg/h).
  symptoms:
    F4: decrease
    F5: decrease
    F6: increase
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-12'
    reason: A weak lift or injection pump moves less fuel; a leak downstream of the meter draws more through
      it while less reaches the cylinders.
- id: lift_pump_outlet_pressure
  description: Pressure between the lift pump and the filter (bar).
  symptoms:
    F3: increase
    F4: decrease
    F5: increase
    F6: decrease
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-12'
    reason: A weak lift pump or a leak lowers the delivery pressure; a clogged filter or an injection
      pump that takes less fuel raises it (the lift pump works against a higher resistance).
- id: leak_off_tank_level
  description: Level switch in the leak-off (drip) tank.
  symptoms:
    F6: increase
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-12'
    reason: Escaping fuel collects in the drip tray and the leak-off tank.
checks:
- id: filter_dp_reading
  name: filter differential pressure reading
  procedure: Read the differential pressure gauge across the fuel filter (or fit a test gauge before and
    after it) at the current load; above 0.8 bar, or 0.3 bar above the value after the last element change,
    is high.
  cost:
    minutes: 5
    engine_stopped: false
  outcomes:
  - high
  - normal
  likelihoods:
    F3:
      high: 0.9
      normal: 0.1
    default:
      high: 0.05
      normal: 0.95
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: A clogged filter shows on its differential pressure, which the standard sensors see only as
      the difference of two noisy pressures; a gauge reading is quick and rarely wrong.
- id: leak_inspection
  name: leak inspection along the fuel lines
  procedure: Walk the low-pressure and high-pressure fuel lines from the day tank to the injectors with
    a torch and a clean cloth; look for wet spots, drips and fuel in the leak-off return and the drip
    tray alarms.
  cost:
    minutes: 20
    engine_stopped: false
  outcomes:
  - found
  - not_found
  likelihoods:
    F6:
      found: 0.85
      not_found: 0.15
    default:
      found: 0.03
      not_found: 0.97
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: Leaks large enough to move the fuel pressures are usually visible; small weeping at fittings
      is common on healthy engines and accounts for the false positives.
- id: lift_pump_delivery
  name: lift pump delivery measurement
  procedure: With the engine stopped, disconnect the lift pump delivery line before the filter and measure
    the delivery into a graduated container over one minute with the pump driven (hand priming or the
    electric drive); compare with the maker's figure.
  cost:
    minutes: 45
    engine_stopped: true
  outcomes:
  - low
  - normal
  likelihoods:
    F4:
      low: 0.9
      normal: 0.1
    default:
      low: 0.05
      normal: 0.95
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: The delivery test is the maker's acceptance test of the feed pump; measured before the filter
      it does not see filter clogging.
- id: injection_pump_element_test
  name: injection pump element test
  procedure: With the engine stopped, test the injection pump elements for delivery and leak-back (spill-timing
    or element pressure test, per the maker's manual); worn elements or a sticking rack show as low delivery.
  cost:
    minutes: 120
    engine_stopped: true
  outcomes:
  - worn
  - good
  likelihoods:
    F5:
      worn: 0.85
      good: 0.15
    default:
      worn: 0.05
      good: 0.95
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: The element test needs the pump specialist's tools and a stopped engine; partial wear is missed
      about one time in seven.
- id: water_separator_drain
  name: water separator drain
  procedure: Open the water separator's drain (and the day tank's sludge cock) into a clear jar; water,
    sludge or a milky fuel is a finding.
  cost:
    minutes: 5
    engine_stopped: false
  outcomes:
  - water
  - clean
  likelihoods:
    F2.lhv_down:
      water: 0.6
      clean: 0.4
    F2.density_up:
      water: 0.5
      clean: 0.5
    F2:
      water: 0.2
      clean: 0.8
    default:
      water: 0.05
      clean: 0.95
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: Water in the fuel (a lower heating value, a higher density) usually shows at the separator;
      other contamination (air, a wrong grade) does not.
- id: fuel_sample
  name: fuel sample density and viscosity
  procedure: Take a fuel sample after the filter and measure its density (hydrometer, at 15 °C) and viscosity
    (viscometer, at 40 °C); compare with the bunker delivery note.
  cost:
    minutes: 30
    engine_stopped: false
  outcomes:
  - off_spec
  - in_spec
  likelihoods:
    F2:
      off_spec: 0.85
      in_spec: 0.15
    default:
      off_spec: 0.05
      in_spec: 0.95
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: A sample measured on board finds most density and viscosity deviations large enough to move
      the injection; bunker fuel at the edge of its specification gives the false positives.
- id: injector_pop_test_cyl1
  name: injector pop test, cylinder 1
  procedure: 'With the engine stopped, pull the injector of cylinder 1 and test it on the pop-test bench:
    opening pressure, spray pattern, dribble and back-leak, per the maker''s manual.'
  cost:
    minutes: 60
    engine_stopped: true
  outcomes:
  - fails
  - passes
  likelihoods:
    F1.cyl1.increase:
      fails: 0.9
      passes: 0.1
    F1.cyl1.decrease:
      fails: 0.9
      passes: 0.1
    default:
      fails: 0.04
      passes: 0.96
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: The pop test is the shop test of an injector; a worn nozzle that still opens at pressure is
      missed about one time in ten, and some healthy injectors fail on dribble.
- id: injector_pop_test_cyl2
  name: injector pop test, cylinder 2
  procedure: 'With the engine stopped, pull the injector of cylinder 2 and test it on the pop-test bench:
    opening pressure, spray pattern, dribble and back-leak, per the maker''s manual.'
  cost:
    minutes: 60
    engine_stopped: true
  outcomes:
  - fails
  - passes
  likelihoods:
    F1.cyl2.increase:
      fails: 0.9
      passes: 0.1
    F1.cyl2.decrease:
      fails: 0.9
      passes: 0.1
    default:
      fails: 0.04
      passes: 0.96
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: The pop test is the shop test of an injector; a worn nozzle that still opens at pressure is
      missed about one time in ten, and some healthy injectors fail on dribble.
- id: injector_pop_test_cyl3
  name: injector pop test, cylinder 3
  procedure: 'With the engine stopped, pull the injector of cylinder 3 and test it on the pop-test bench:
    opening pressure, spray pattern, dribble and back-leak, per the maker''s manual.'
  cost:
    minutes: 60
    engine_stopped: true
  outcomes:
  - fails
  - passes
  likelihoods:
    F1.cyl3.increase:
      fails: 0.9
      passes: 0.1
    F1.cyl3.decrease:
      fails: 0.9
      passes: 0.1
    default:
      fails: 0.04
      passes: 0.96
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: The pop test is the shop test of an injector; a worn nozzle that still opens at pressure is
      missed about one time in ten, and some healthy injectors fail on dribble.
- id: injector_pop_test_cyl4
  name: injector pop test, cylinder 4
  procedure: 'With the engine stopped, pull the injector of cylinder 4 and test it on the pop-test bench:
    opening pressure, spray pattern, dribble and back-leak, per the maker''s manual.'
  cost:
    minutes: 60
    engine_stopped: true
  outcomes:
  - fails
  - passes
  likelihoods:
    F1.cyl4.increase:
      fails: 0.9
      passes: 0.1
    F1.cyl4.decrease:
      fails: 0.9
      passes: 0.1
    default:
      fails: 0.04
      passes: 0.96
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: The pop test is the shop test of an injector; a worn nozzle that still opens at pressure is
      missed about one time in ten, and some healthy injectors fail on dribble.
- id: injector_pop_test_cyl5
  name: injector pop test, cylinder 5
  procedure: 'With the engine stopped, pull the injector of cylinder 5 and test it on the pop-test bench:
    opening pressure, spray pattern, dribble and back-leak, per the maker''s manual.'
  cost:
    minutes: 60
    engine_stopped: true
  outcomes:
  - fails
  - passes
  likelihoods:
    F1.cyl5.increase:
      fails: 0.9
      passes: 0.1
    F1.cyl5.decrease:
      fails: 0.9
      passes: 0.1
    default:
      fails: 0.04
      passes: 0.96
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: The pop test is the shop test of an injector; a worn nozzle that still opens at pressure is
      missed about one time in ten, and some healthy injectors fail on dribble.
- id: injector_pop_test_cyl6
  name: injector pop test, cylinder 6
  procedure: 'With the engine stopped, pull the injector of cylinder 6 and test it on the pop-test bench:
    opening pressure, spray pattern, dribble and back-leak, per the maker''s manual.'
  cost:
    minutes: 60
    engine_stopped: true
  outcomes:
  - fails
  - passes
  likelihoods:
    F1.cyl6.increase:
      fails: 0.9
      passes: 0.1
    F1.cyl6.decrease:
      fails: 0.9
      passes: 0.1
    default:
      fails: 0.04
      passes: 0.96
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: The pop test is the shop test of an injector; a worn nozzle that still opens at pressure is
      missed about one time in ten, and some healthy injectors fail on dribble.
- id: thermocouple_cross_check_cyl1
  name: thermocouple cross-check, exhaust_temp_cyl1
  procedure: Measure the exhaust temperature at the cylinder 1 exhaust thermocouple with a hand-held pyrometer
    or a reference probe and compare with the logged exhaust_temp_cyl1; a difference above 15 K is a finding.
    Check the connector and the compensating cable.
  cost:
    minutes: 10
    engine_stopped: false
  outcomes:
  - disagrees
  - agrees
  likelihoods:
    S1.cyl1.increase:
      disagrees: 0.9
      agrees: 0.1
    S1.cyl1.decrease:
      disagrees: 0.9
      agrees: 0.1
    default:
      disagrees: 0.03
      agrees: 0.97
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: A drifting thermocouple reads differently from a reference probe; an injector fault moves
      the real temperature, so the two agree.
- id: thermocouple_cross_check_cyl2
  name: thermocouple cross-check, exhaust_temp_cyl2
  procedure: Measure the exhaust temperature at the cylinder 2 exhaust thermocouple with a hand-held pyrometer
    or a reference probe and compare with the logged exhaust_temp_cyl2; a difference above 15 K is a finding.
    Check the connector and the compensating cable.
  cost:
    minutes: 10
    engine_stopped: false
  outcomes:
  - disagrees
  - agrees
  likelihoods:
    S1.cyl2.increase:
      disagrees: 0.9
      agrees: 0.1
    S1.cyl2.decrease:
      disagrees: 0.9
      agrees: 0.1
    default:
      disagrees: 0.03
      agrees: 0.97
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: A drifting thermocouple reads differently from a reference probe; an injector fault moves
      the real temperature, so the two agree.
- id: thermocouple_cross_check_cyl3
  name: thermocouple cross-check, exhaust_temp_cyl3
  procedure: Measure the exhaust temperature at the cylinder 3 exhaust thermocouple with a hand-held pyrometer
    or a reference probe and compare with the logged exhaust_temp_cyl3; a difference above 15 K is a finding.
    Check the connector and the compensating cable.
  cost:
    minutes: 10
    engine_stopped: false
  outcomes:
  - disagrees
  - agrees
  likelihoods:
    S1.cyl3.increase:
      disagrees: 0.9
      agrees: 0.1
    S1.cyl3.decrease:
      disagrees: 0.9
      agrees: 0.1
    default:
      disagrees: 0.03
      agrees: 0.97
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: A drifting thermocouple reads differently from a reference probe; an injector fault moves
      the real temperature, so the two agree.
- id: thermocouple_cross_check_cyl4
  name: thermocouple cross-check, exhaust_temp_cyl4
  procedure: Measure the exhaust temperature at the cylinder 4 exhaust thermocouple with a hand-held pyrometer
    or a reference probe and compare with the logged exhaust_temp_cyl4; a difference above 15 K is a finding.
    Check the connector and the compensating cable.
  cost:
    minutes: 10
    engine_stopped: false
  outcomes:
  - disagrees
  - agrees
  likelihoods:
    S1.cyl4.increase:
      disagrees: 0.9
      agrees: 0.1
    S1.cyl4.decrease:
      disagrees: 0.9
      agrees: 0.1
    default:
      disagrees: 0.03
      agrees: 0.97
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: A drifting thermocouple reads differently from a reference probe; an injector fault moves
      the real temperature, so the two agree.
- id: thermocouple_cross_check_cyl5
  name: thermocouple cross-check, exhaust_temp_cyl5
  procedure: Measure the exhaust temperature at the cylinder 5 exhaust thermocouple with a hand-held pyrometer
    or a reference probe and compare with the logged exhaust_temp_cyl5; a difference above 15 K is a finding.
    Check the connector and the compensating cable.
  cost:
    minutes: 10
    engine_stopped: false
  outcomes:
  - disagrees
  - agrees
  likelihoods:
    S1.cyl5.increase:
      disagrees: 0.9
      agrees: 0.1
    S1.cyl5.decrease:
      disagrees: 0.9
      agrees: 0.1
    default:
      disagrees: 0.03
      agrees: 0.97
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: A drifting thermocouple reads differently from a reference probe; an injector fault moves
      the real temperature, so the two agree.
- id: thermocouple_cross_check_cyl6
  name: thermocouple cross-check, exhaust_temp_cyl6
  procedure: Measure the exhaust temperature at the cylinder 6 exhaust thermocouple with a hand-held pyrometer
    or a reference probe and compare with the logged exhaust_temp_cyl6; a difference above 15 K is a finding.
    Check the connector and the compensating cable.
  cost:
    minutes: 10
    engine_stopped: false
  outcomes:
  - disagrees
  - agrees
  likelihoods:
    S1.cyl6.increase:
      disagrees: 0.9
      agrees: 0.1
    S1.cyl6.decrease:
      disagrees: 0.9
      agrees: 0.1
    default:
      disagrees: 0.03
      agrees: 0.97
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: A drifting thermocouple reads differently from a reference probe; an injector fault moves
      the real temperature, so the two agree.
- id: thermocouple_cross_check_turbine_flywheel
  name: thermocouple cross-check, turbine_inlet_temp_flywheel
  procedure: Measure the exhaust temperature at the turbine inlet thermocouple, cylinders 1-3 with a hand-held
    pyrometer or a reference probe and compare with the logged turbine_inlet_temp_flywheel; a difference
    above 15 K is a finding. Check the connector and the compensating cable.
  cost:
    minutes: 10
    engine_stopped: false
  outcomes:
  - disagrees
  - agrees
  likelihoods:
    S1.turbine_flywheel.increase:
      disagrees: 0.9
      agrees: 0.1
    S1.turbine_flywheel.decrease:
      disagrees: 0.9
      agrees: 0.1
    default:
      disagrees: 0.03
      agrees: 0.97
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: A drifting thermocouple reads differently from a reference probe; an injector fault moves
      the real temperature, so the two agree.
- id: thermocouple_cross_check_turbine_gear
  name: thermocouple cross-check, turbine_inlet_temp_gear
  procedure: Measure the exhaust temperature at the turbine inlet thermocouple, cylinders 4-6 with a hand-held
    pyrometer or a reference probe and compare with the logged turbine_inlet_temp_gear; a difference above
    15 K is a finding. Check the connector and the compensating cable.
  cost:
    minutes: 10
    engine_stopped: false
  outcomes:
  - disagrees
  - agrees
  likelihoods:
    S1.turbine_gear.increase:
      disagrees: 0.9
      agrees: 0.1
    S1.turbine_gear.decrease:
      disagrees: 0.9
      agrees: 0.1
    default:
      disagrees: 0.03
      agrees: 0.97
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: A drifting thermocouple reads differently from a reference probe; an injector fault moves
      the real temperature, so the two agree.
- id: charge_air_comparison
  name: charge-air temperature comparison
  procedure: Compare the charge-air temperature after the cooler (or the sea-water and engine-room temperatures)
    with those of the healthy data the model was identified on; a difference above 3 K is a finding.
  cost:
    minutes: 10
    engine_stopped: false
  outcomes:
  - differs
  - same
  likelihoods:
    C1:
      differs: 0.85
      same: 0.15
    default:
      differs: 0.1
      same: 0.9
  provenance:
    source: expert
    author: fdi-expert founding team
    date: '2026-12-13'
    reason: Intake air a few kelvin away from identification moves every exhaust temperature together;
      the comparison is read off gauges, and weather changes make it differ about one time in ten anyway.
