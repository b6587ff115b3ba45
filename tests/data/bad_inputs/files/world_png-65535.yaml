image: img_png-65535.png
resolution: 0.05
origin: [0, 0, 0]
