bounds: [0, 0, 6, 6]
shapes:
	- {type: rect}
