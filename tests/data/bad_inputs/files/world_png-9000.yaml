image: img_png-9000.png
resolution: 0.05
origin: [0, 0, 0]
