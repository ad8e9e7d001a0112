name: delay_1ms
description: 1 ms of extra actuator delay
sim: {extra_delay_ms: 1.0}
