name: drum_dynamics_x0.5
description: drum inertia and damping x 0.5 (a faster, less damped drum mode)
sim: {drum_dynamics_scale: 0.5}
