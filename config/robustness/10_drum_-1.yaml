name: drum_-1%
description: every drum radius -1 %
sim: {drum_radius_scale: 0.99}
