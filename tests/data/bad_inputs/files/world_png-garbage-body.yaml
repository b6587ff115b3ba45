image: img_png-garbage-body.png
resolution: 0.05
origin: [0, 0, 0]
