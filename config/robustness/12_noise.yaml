name: noise
description: encoder noise 1 count and tension noise 1 N (std dev)
sim: {encoder_noise_counts: 1.0, tension_noise_n: 1.0}
