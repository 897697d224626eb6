name: grasper
markers:
  kind: aruco
  dictionary: DICT_4X4_50
  id: 7
  size: 50.0
model:
  mesh: instrument.obj
  sharp_angle_deg: 45
tip: [23.6, 0, 0]
