name: com_10mm_z
description: centre of mass 10 mm below M
sim: {com_offset_m: [0.0, 0.0, -0.01]}
