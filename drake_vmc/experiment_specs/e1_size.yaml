# E1 size robustness: each grasp type's three planning sizes, each plan on
# the nine objects of its shape in the published set (81 trials).
name: e1_size
kind: size
methods: [vmc]
