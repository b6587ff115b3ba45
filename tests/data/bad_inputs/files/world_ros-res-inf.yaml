image: ok.pgm
resolution: .inf
origin: [0, 0, 0]
