image: ok.pgm
resolution: 0.05
origin: [1.0e+300, 0, 0]
