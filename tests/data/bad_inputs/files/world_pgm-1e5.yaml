image: img_pgm-1e5.pgm
resolution: 0.05
origin: [0, 0, 0]
