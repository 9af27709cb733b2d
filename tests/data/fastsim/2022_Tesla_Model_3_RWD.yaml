---
name: 2022 Tesla Model 3 RWD
year: 2022
hvac:
  LumpedCabinAndRES:
    te_set_cab_kelvin: 295.15
    te_deadband_cab_kelvin: 0.5
    p_cabin_watts_per_kelvin: 949.8751296735766
    i_cabin: 36.704150367388294
    pwr_i_max_cabin_watts: 15000.0
    d_cabin: 10.77405298103656
    te_set_res_kelvin: 295.15
    te_deadband_res_kelvin: 15.0
    p_res_watts_per_kelvin: 8.37859134449772
    i_res: 1.0931806036967113
    pwr_i_max_res_watts: 15000.0
    d_res: 10.77405298103656
    pwr_thrml_max_watts: 15000.0
    frac_of_ideal_cop: 0.1672948274768393
    cabin_heat_source: HeatPump
    res_heat_source: HeatPump
    res_cooling_source: HVAC
    pwr_aux_for_hvac_cab_max_watts: 5000.0
    pwr_aux_for_hvac_res_max_watts: 5000.0
    save_interval: 1
cabin:
  LumpedCabin:
    # scaled relative to vehicle wheelbase times witdth of
    # cal_and_val/thermal/f3-vehicles/2020 Chevrolet Bolt EV.yaml 
    cab_shell_htc_to_amb_watts_per_square_meter_kelvin: 17.40594588729652
    # scaled relative to vehicle wheelbase times witdth of
    # cal_and_val/thermal/f3-vehicles/2020 Chevrolet Bolt EV.yaml 
    cab_htc_to_amb_stop_watts_per_square_meter_kelvin: 271.93316068664683
    # scaled relative to vehicle mass of
    # cal_and_val/thermal/f3-vehicles/2020 Chevrolet Bolt EV.yaml 
    heat_capacitance_joules_per_kelvin: 80122.89559295388
    # scaled relative to vehicle wheelbase times witdth of
    # cal_and_val/thermal/f3-vehicles/2020 Chevrolet Bolt EV.yaml 
    length_meters: 6.605402324062461
    # https://www.kbb.com/nissan/leaf/2016/
    width_meters: 1.84912
    save_interval: 1
pt_type:
  BatteryElectricVehicle:
    res:
      thrml:
        RESLumpedThermal:
          heat_capacitance_joules_per_kelvin: 158336.26498645396
          conductance_to_amb_watts_per_kelvin: 47.68760165881292
          conductance_to_cab_watts_per_kelvin: 0.9883223255792184
          save_interval: 1
      mass_kilograms: ~
      specific_energy_joules_per_kilogram: ~
      pwr_out_max_watts: 201227.4239
      energy_capacity_joules: 194400000.0
      eff_interp:
        Constant: 0.9848857801796105
      min_soc: 0.05
      max_soc: 0.98
      save_interval: 1
    em:
      eff_interp_achieved:
        data:
          grid:
            - v: 1
              dim:
                - 11
              data:
                - 0.0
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
            v: 1
            dim:
              - 11
            data:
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
        strategy: LeftNearest
        extrapolate: Error
      eff_interp_at_max_input:
        data:
          grid:
            - v: 1
              dim:
                - 11
              data:
                - 0.0
                - 0.023255813953488372
                - 0.045454545454545456
                - 0.06666666666666667
                - 0.0879120879120879
                - 0.10869565217391304
                - 0.2127659574468085
                - 0.4210526315789474
                - 0.631578947368421
                - 0.851063829787234
                - 1.075268817204301
          values:
            v: 1
            dim:
              - 11
            data:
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
        strategy: LeftNearest
        extrapolate: Error
      pwr_out_max_watts: 239000.0
      specific_pwr_watts_per_kilogram: ~
      mass_kilograms: ~
      save_interval: 1
    transmission:
      mass_kilograms: ~
      eff_interp: 0.98
      save_interval: 1
    mass_kilograms: ~
chassis:
  drag_coef: 0.23
  frontal_area_square_meters: 2.22
  wheel_rr_coef: 0.007
  wheel_inertia_kilogram_square_meters: 0.815
  num_wheels: 4
  wheel_radius_meters: 0.33435
  cg_height_meters: -0.53
  wheel_fric_coef: 0.7
  drive_type: RWD
  drive_axle_weight_frac: 0.59
  wheel_base_meters: 2.87528
mass_kilograms: 1752.0
pwr_aux_base_watts: 250.0

save_interval: 1
state:
  i: 0
  pwr_prop_fwd_max_watts: 0.0
  pwr_prop_bwd_max_watts: 0.0
  pwr_tractive_watts: 0.0
  pwr_tractive_for_cyc_watts: 0.0
  energy_tractive_joules: 0.0
  pwr_aux_watts: 0.0
  energy_aux_joules: 0.0
  pwr_drag_watts: 0.0
  energy_drag_joules: 0.0
  pwr_accel_watts: 0.0
  energy_accel_joules: 0.0
  pwr_ascent_watts: 0.0
  energy_ascent_joules: 0.0
  pwr_rr_watts: 0.0
  energy_rr_joules: 0.0
  pwr_whl_inertia_watts: 0.0
  energy_whl_inertia_joules: 0.0
  pwr_brake_watts: 0.0
  energy_brake_joules: 0.0
  cyc_met: true
  cyc_met_overall: true
  speed_ach_meters_per_second: 0.0
  dist_meters: 0.0
  grade_curr: 0.0
  elev_curr_meters: 180.0
  air_density_kilograms_per_cubic_meter: 1.172
  mass_kilograms: .nan
