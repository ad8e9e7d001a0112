name: ea_x0.8
description: cable stiffness EA x 0.8
sim: {ea_scale: 0.8}
