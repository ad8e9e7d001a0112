name: combo_soft_heavy
description: EA x 0.8, mass +20 %, drum radius +1 %, noise (1 count, 1 N), 1 ms delay
sim: {ea_scale: 0.8, mass_scale: 1.2, drum_radius_scale: 1.01, encoder_noise_counts: 1.0, tension_noise_n: 1.0, extra_delay_ms: 1.0}
