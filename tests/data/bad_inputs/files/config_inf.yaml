vehicle: {max_speed_mps: .inf}
