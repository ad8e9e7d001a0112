# The simulated robot is the model: the baseline of the suite.
name: nominal
description: the simulated robot is the model (baseline)
