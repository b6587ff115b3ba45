image: ok.pgm
resolution: 0.05
origin: [.nan, 0, 0]
