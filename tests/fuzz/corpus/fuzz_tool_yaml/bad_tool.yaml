name: bad
markers:
  kind: spheres
  radius: -3
  color: {hsv_low: [20, 100, 100], hsv_high: [35, 255, 255]}
  points: [[0,0,0],[75,0,0],[23,104,0],[43,42,17]]
tip: [0, 0, 0]
