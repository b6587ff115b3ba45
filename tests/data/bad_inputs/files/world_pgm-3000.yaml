image: img_pgm-3000.pgm
resolution: 0.05
origin: [0, 0, 0]
