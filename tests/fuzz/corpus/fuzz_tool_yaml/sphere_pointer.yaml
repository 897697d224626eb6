name: sphere_pointer
markers:
  kind: spheres
  radius: 10.0
  color:
    hsv_low:  [20, 100, 100]
    hsv_high: [35, 255, 255]
  points:
    - [0.0, 0.0, 0.0]
    - [75.0, 0.0, 0.0]
    - [23.0, 104.0, 0.0]
    - [43.0, 42.0, 17.0]
tip: [0.0, -120.0, 0.0]
