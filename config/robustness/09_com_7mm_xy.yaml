name: com_7mm_xy
description: centre of mass 5 mm along x and 5 mm along y off M
sim: {com_offset_m: [0.005, 0.005, 0.0]}
