image: img_pgm-bad-header.pgm
resolution: 0.05
origin: [0, 0, 0]
