# 2022 Tesla Model 3 RWD: exported by evopt for FASTSim 3.1.0 (Vehicle.from_file).
# design: battery_capacity_kwh = 67.11175432839477, peak_power_kw = 111.33587258424893, payload_kg = 100.0
# regenerate: evopt export-fastsim tesla_model3_rwd -o tests/data/fastsim/exported/tesla_model3_rwd.yaml
name: 2022 Tesla Model 3 RWD
pt_type:
  BEV:
    res:
      thrml: None
      pwr_out_max_watts: 201227.4239
      energy_capacity_joules: 241602315.58222115
      eff_interp:
        Constant: 0.9848857801796105
      min_soc: 0.050000000000000044
      max_soc: 0.98
    em:
      eff_interp_achieved:
        data:
          grid:
          - - 0.0
            - 0.02
            - 0.04
            - 0.06
            - 0.08
            - 0.1
            - 0.2
            - 0.4
            - 0.6
            - 0.8
            - 1.0
          values:
          - 0.84
          - 0.86
          - 0.88
          - 0.9
          - 0.91
          - 0.92
          - 0.9400000000000001
          - 0.95
          - 0.95
          - 0.9400000000000001
          - 0.93
        strategy:
          Step: Lower
        extrapolate: Error
      pwr_out_max_watts: 111335.87258424894
    transmission:
      eff_interp: 0.98
chassis:
  drag_coef: 0.23
  frontal_area_square_meters: 2.22
  wheel_rr_coef: 0.007
  wheel_inertia_kilogram_square_meters: 0.815
  num_wheels: 4
  wheel_radius_meters: 0.33435
  cg_height_meters: 0.53
  wheel_fric_coef: 0.8
  drive_type: FWD
  drive_axle_weight_frac: 0.61
  wheel_base_meters: 2.588
cabin: None
hvac: None
mass_kilograms: 1932.5844056034505
pwr_aux_base_watts: 250.0
