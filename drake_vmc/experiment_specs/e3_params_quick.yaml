# E3, quick: alpha and c0 at -25 and +25 % on the middle primitives (12 trials).
name: e3_params_quick
kind: params
methods: [vmc]
plan_sizes: [cylinder_2.5, sphere_3.75, box_1.25]
params: [alpha, c0]
factors: [0.75, 1.25]
