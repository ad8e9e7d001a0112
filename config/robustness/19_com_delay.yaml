name: com_delay
description: CoM 10 mm along x with 1 ms delay (the platform's rotation coupled to its translation)
sim: {com_offset_m: [0.01, 0.0, 0.0], extra_delay_ms: 1.0}
