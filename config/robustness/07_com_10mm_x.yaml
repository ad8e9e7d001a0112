name: com_10mm_x
description: centre of mass 10 mm off M along x
sim: {com_offset_m: [0.01, 0.0, 0.0]}
