# Reference engine: a Baudouin 6M26SRP1-like 6-cylinder marine Diesel.
# Written by models/derive_reference.py from ../shared/reference/engine-facts.md;
# do not edit by hand, re-run the script. SI units (see each constant's unit).
schema_version: 1
kind: fdi-expert-model
name: reference-engine
constants:
  n_cyl:
    value: 6
    unit: '-'
    source: 'engine-facts.md: 6 cylinders in line'
  V_cyl:
    value: 0.002651
    unit: m^3
    source: 'engine-facts.md: 15.9 L total'
  p_a:
    value: 240000.0
    unit: Pa
    source: '[est] rated boost, 2.4 bar abs; eta_v (eq. 5) absorbs boost falling with load'
  T_a:
    value: 318.15
    unit: K
    source: '[est] 45 degC after the after-cooler'
  r_air:
    value: 287.05
    unit: J/(kg K)
    source: specific gas constant of dry air
  LHV:
    value: 42700000.0
    unit: J/kg
    source: 'engine-facts.md: marine gas oil 42.7 MJ/kg'
  eta_m:
    value: 0.85
    unit: '-'
    source: '[est] fixed: the scale of eta_m cannot be told from d_c (eq. 8)'
  rho_c:
    value: 820.0
    unit: kg/m^3
    source: 'engine-facts.md: ~820 kg/m^3 at 40 degC'
  mu_c:
    value: 0.0025
    unit: Pa s
    source: 'engine-facts.md: ~2.5e-3 Pa s at 40 degC'
  P_ref:
    value: 88675.49956986177
    unit: Pa
    source: fitted to the nominal map's P_epi (overflow valve, engine-facts.md 0.9-1.5 bar)
  b_c:
    value:
    - -5.877732018127002e-06
    - 7.564001248349205e-05
    - 5.3075701841260824e-05
    unit: kg/rad (x_rack as fraction of travel)
    source: least squares through the nominal map's fuel flow per radian (engine-facts.md)
  a_c:
    value:
    - 0.48631530408888946
    - -0.0019323453716911835
    - 2.096033888428513e-05
    unit: '- (omega in rad/s)'
    source: quadratic through the nominal map's air flow (fuel x air/fuel ratio) / eq. (6)
  d_c:
    value:
    - 0.018002789029653576
    - -0.00018195295853150965
    - -7.78192639568069e-07
    - -2.873001432132839e-06
    - 5.150945312946148e-08
    - 1.5628003758351348e-08
    - -2.906130255285405e-10
    unit: '- (omega in rad/s)'
    source: least squares to a physical power surface reproducing the nominal map's power and BSFC
  a_T:
    value:
      ech1:
      - 2401.7300192647135
      - -36.96840520256544
      - -2.1153187056714384e-20
      - 13313.754162615922
      - 0.0
      ech2:
      - 2279.3159406596305
      - -35.49744702121113
      - -2.0126333316097178e-20
      - 13313.754162615922
      - 0.0
      ech3:
      - 2439.054242846238
      - -37.376359323638404
      - -2.146124317889954e-20
      - 13313.754162615922
      - 0.0
      ech4:
      - 2241.9917170781055
      - -35.089492900138175
      - -1.9818277193912016e-20
      - 13313.754162615922
      - 0.0
      ech5:
      - 2352.7643878226804
      - -36.380021930023716
      - -2.07424455604675e-20
      - 13313.754162615922
      - 0.0
      ech6:
      - 2254.8331249386138
      - -35.20325538494026
      - -1.992096256797374e-20
      - 13313.754162615922
      - 0.0
      flw:
      - 2358.966734256861
      - -37.41407051580499
      - -2.0913587850570367e-20
      - 13313.754162615922
      - 0.0
      dis:
      - 2268.7964099464666
      - -36.35759007170072
      - -2.0160561774117753e-20
      - 13313.754162615922
      - 0.0
    unit: K (a_c4..a_c8 of eq. 10; a_c8 = 0 fixes the redundant constant)
    source: reduced eq. (10) fitted to the nominal map's temperatures; per-cylinder spread [est]
  filter:
    length:
      value: 0.11663133067702376
      unit: m
    diameter:
      value: 0.004
      unit: m
    b:
      value:
      - 4.80439102774782e-07
      - 6.5928851503226175e-09
      - 0.0
      unit: m^3/rad (feed pump volume per radian)
    source: 'fictive pipe, D 4 mm [est]; length and rack term fitted to the map''s P_dfc; volume flow:
      feed pump ~5.5 L/min at rated'
  feed:
    length:
      value: 1.3981881017921147
      unit: m
    diameter:
      value: 0.005
      unit: m
    b:
      value:
      - 7.198470116671102e-07
      - -2.6240476529049555e-07
      - 0.0
      unit: m^3/rad (feed pump volume per radian)
    source: fictive pipe, D 5 mm [est]; length and rack term fitted to the map's P_epi
noise:
  engine_power:
    std: 1.4583723265073172
    bias: 0.0
  fuel_filter_inlet_pressure:
    std: 0.015289394012562135
    bias: 0.0
  pump_inlet_pressure:
    std: 0.01521116027640638
    bias: 0.0
  exhaust_temp_cyl1:
    std: 4.960578107605903
    bias: 0.0
  exhaust_temp_cyl2:
    std: 4.7615221905127445
    bias: 0.0
  exhaust_temp_cyl3:
    std: 5.05425482244058
    bias: 0.0
  exhaust_temp_cyl4:
    std: 4.6974845036527935
    bias: 0.0
  exhaust_temp_cyl5:
    std: 4.890976009722693
    bias: 0.0
  exhaust_temp_cyl6:
    std: 4.735105087179132
    bias: 0.0
  turbine_inlet_temp_flywheel:
    std: 4.923377020651885
    bias: 0.0
  turbine_inlet_temp_gear:
    std: 4.7762695530529795
    bias: 0.0
  fuel_filter_dp:
    std: 0.02124017377071833
    bias: 0.0
correlation:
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
  matrix:
  - - 1.0
    - -0.0557
    - -0.0339
    - 0.5079
    - 0.5058
    - 0.5111
    - 0.5039
    - 0.5112
    - 0.507
    - 0.5058
    - 0.5104
  - - -0.0557
    - 1.0
    - 0.0301
    - -0.1037
    - -0.1023
    - -0.1019
    - -0.1036
    - -0.1011
    - -0.1029
    - -0.1037
    - -0.108
  - - -0.0339
    - 0.0301
    - 1.0
    - -0.0944
    - -0.096
    - -0.0916
    - -0.0931
    - -0.0954
    - -0.0895
    - -0.0953
    - -0.0887
  - - 0.5079
    - -0.1037
    - -0.0944
    - 1.0
    - 0.9038
    - 0.9105
    - 0.9046
    - 0.9028
    - 0.9043
    - 0.9059
    - 0.9039
  - - 0.5058
    - -0.1023
    - -0.096
    - 0.9038
    - 1.0
    - 0.9052
    - 0.8979
    - 0.9011
    - 0.8999
    - 0.902
    - 0.8992
  - - 0.5111
    - -0.1019
    - -0.0916
    - 0.9105
    - 0.9052
    - 1.0
    - 0.9051
    - 0.9074
    - 0.9053
    - 0.9087
    - 0.9049
  - - 0.5039
    - -0.1036
    - -0.0931
    - 0.9046
    - 0.8979
    - 0.9051
    - 1.0
    - 0.9006
    - 0.8988
    - 0.902
    - 0.8989
  - - 0.5112
    - -0.1011
    - -0.0954
    - 0.9028
    - 0.9011
    - 0.9074
    - 0.9006
    - 1.0
    - 0.9018
    - 0.9046
    - 0.9015
  - - 0.507
    - -0.1029
    - -0.0895
    - 0.9043
    - 0.8999
    - 0.9053
    - 0.8988
    - 0.9018
    - 1.0
    - 0.9029
    - 0.8991
  - - 0.5058
    - -0.1037
    - -0.0953
    - 0.9059
    - 0.902
    - 0.9087
    - 0.902
    - 0.9046
    - 0.9029
    - 1.0
    - 0.902
  - - 0.5104
    - -0.108
    - -0.0887
    - 0.9039
    - 0.8992
    - 0.9049
    - 0.8989
    - 0.9015
    - 0.8991
    - 0.902
    - 1.0
sensors:
  noise_std:
    engine_speed: 2.0
    rack_position: 0.3
    engine_power: 0.3
    fuel_filter_inlet_pressure: 0.015
    pump_inlet_pressure: 0.015
    exhaust_temp_cyl1: 1.5
    exhaust_temp_cyl2: 1.5
    exhaust_temp_cyl3: 1.5
    exhaust_temp_cyl4: 1.5
    exhaust_temp_cyl5: 1.5
    exhaust_temp_cyl6: 1.5
    turbine_inlet_temp_flywheel: 1.5
    turbine_inlet_temp_gear: 1.5
  power_noise_rel: 0.005
  temperature_tau_s: 10.0
  probe_bias_std: 0.0
operating_range:
  engine_speed:
  - 600.0
  - 1900.0
  rack_position:
  - 10.0
  - 100.0
  idle_speed: 650.0
  envelope:
    engine_speed:
    - 600.0
    - 700.0
    - 800.0
    - 900.0
    - 1000.0
    - 1100.0
    - 1200.0
    - 1300.0
    - 1400.0
    - 1500.0
    - 1600.0
    - 1700.0
    - 1800.0
    - 1900.0
    rack_min:
    - 20.3
    - 21.7
    - 24.5
    - 27.3
    - 30.1
    - 33.6
    - 37.1
    - 40.95
    - 44.8
    - 49.0
    - 53.2
    - 57.75
    - 62.3
    - 62.3
    rack_max:
    - 33.35
    - 35.65
    - 40.25
    - 44.85
    - 49.45
    - 55.2
    - 60.95
    - 67.275
    - 73.6
    - 80.5
    - 87.4
    - 94.875
    - 100.0
    - 100.0
provenance:
  method: derived from engine-facts.md by models/derive_reference.py
  data: engine-facts.md nominal map (no bench data)
  noise: residuals of a simulated healthy bench run, 200 points x 60 s at 1 Hz, seed 20261212, sensor
    noise of engine-facts.md
  nominal_map_worst_error_percent: 4.42
  date: '2026-12-12'
