name: combo_extremes
description: EA x 0.5, mass +20 %, CoM 10 mm along x, noise (1 count, 1 N), 1 ms delay
sim: {ea_scale: 0.5, mass_scale: 1.2, com_offset_m: [0.01, 0.0, 0.0], encoder_noise_counts: 1.0, tension_noise_n: 1.0, extra_delay_ms: 1.0}
