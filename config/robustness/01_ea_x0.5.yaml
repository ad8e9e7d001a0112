name: ea_x0.5
description: cable stiffness EA x 0.5
sim: {ea_scale: 0.5}
