grid: {devote_on_miss: 7}
