sim: {time_limit_s: 36000, physics_dt_s: 0.0001}
