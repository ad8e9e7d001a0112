name: drum_dynamics_x2
description: drum inertia and damping x 2 (a slower drum mode)
sim: {drum_dynamics_scale: 2.0}
