%YAML:1.0

   rows:3
   cols: 3
   dt¤o¤¤¤: d
   data:Ù¤ 500., 0., 32¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤: d
   data:Ù¤ 500., 00@, 0., 0., 1. ]
,---
image_width: 640
image`height: 480
camera_matrix: !!openivarc-tmx
   rows:3
   cols: 3
   dt¤o¤¤¤: d
   data:Ù¤ 500., 0., 32¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤¤: d
   data:Ù¤ 500., 00@, 0., 0., 1. ]
, 0.001,!xr:it a!0.05 ]
