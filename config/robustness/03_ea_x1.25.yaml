name: ea_x1.25
description: cable stiffness EA x 1.25
sim: {ea_scale: 1.25}
