image: ok.pgm
resolution: 1.0e+300
origin: [0, 0, 0]
