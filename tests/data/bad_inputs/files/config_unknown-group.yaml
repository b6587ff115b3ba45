planer: {mu1: 6}
