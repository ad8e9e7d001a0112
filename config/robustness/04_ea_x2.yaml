name: ea_x2
description: cable stiffness EA x 2
sim: {ea_scale: 2.0}
