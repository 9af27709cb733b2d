# 2022 Renault Zoe ZE50 R135: exported by evopt for FASTSim 3.1.0 (Vehicle.from_file).
# design: battery_capacity_kwh = 50.0, peak_power_kw = 112.85453970804234, payload_kg = 100.0
# regenerate: evopt export-fastsim renault_zoe_ze50 -o tests/data/fastsim/exported/renault_zoe_ze50.yaml
name: 2022 Renault Zoe ZE50 R135
pt_type:
  BEV:
    res:
      thrml: None
      pwr_out_max_watts: 1000000.0
      energy_capacity_joules: 180000000.0
      eff_interp:
        Constant: 0.9848857801796105
      min_soc: 0.029000000000000026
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
        strategy: Linear
        extrapolate: Error
      pwr_out_max_watts: 112854.53970804234
    transmission:
      eff_interp: 0.92
chassis:
  drag_coef: 0.33
  frontal_area_square_meters: 2.5121646
  wheel_rr_coef: 0.009
  wheel_inertia_kilogram_square_meters: 0.815
  num_wheels: 4
  wheel_radius_meters: 0.31045
  cg_height_meters: 0.53
  wheel_fric_coef: 0.8
  drive_type: FWD
  drive_axle_weight_frac: 0.61
  wheel_base_meters: 2.588
cabin: None
hvac: None
mass_kilograms: 1670.7853846153846
pwr_aux_base_watts: 250.0
