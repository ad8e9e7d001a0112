name: combo_stiff_light
description: EA x 1.25, mass -20 %, drum radius -1 %, CoM 10 mm along x, noise (1 count, 1 N)
sim: {ea_scale: 1.25, mass_scale: 0.8, drum_radius_scale: 0.99, com_offset_m: [0.01, 0.0, 0.0], encoder_noise_counts: 1.0, tension_noise_n: 1.0}
