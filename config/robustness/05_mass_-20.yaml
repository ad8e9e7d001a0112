name: mass_-20%
description: platform mass -20 %
sim: {mass_scale: 0.8}
