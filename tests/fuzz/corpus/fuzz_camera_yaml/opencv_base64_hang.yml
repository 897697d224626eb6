%YAML:1.0
---
image_width: 640
imageheight: 480
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: !!binary |
     } MWQgICAgICAgICAgICAgICAgICAgICAgAAAAAAAkjEAAAAAAAAAAAAAAAAAAAHRA
      AAAAAAAAAAAAAAAAACyMQAAAAAAAAG5AAAAAAAAAAAAAAAAAAAAAAAAAAAAAAPA/
distortion_coefficents: !!opencv-matrix
   rows: 5
   cols: 1
   dz: d
   data: !!binary |
      MWQgICAgICAgICAgICAgICAgICAgICAgexSuR+F6hD97FK5H4XqUv/p+arx0k2g/
      /Knx0k1icL97FK5H4Xp0Pw==
