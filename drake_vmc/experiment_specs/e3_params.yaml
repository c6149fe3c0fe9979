# E3 parameter sensitivity: each stiffness and damping parameter of Table I
# scaled independently by -25, -12.5, +12.5, +25 %, re-planned, on the nine
# planning primitives (252 trials).
name: e3_params
kind: params
methods: [vmc]
params: [k_s, k0, alpha, beta, c_max, c0, c1]
factors: [0.75, 0.875, 1.125, 1.25]
