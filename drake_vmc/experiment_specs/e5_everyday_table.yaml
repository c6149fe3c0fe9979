# E5 from the table: each everyday mesh found lying on a plain table in a
# resting pose drawn with the poses' probabilities (seed), at its catalog
# mass; the table's candidates (the ball from the top and the lying wrap
# with their fingers stopping on the table, the standing wrap, the tip
# pinch of a box or low object) scored with the table's weights and
# the cheapest that stands and is reached tried. Point mesh_dir at your
# object meshes.
name: e5_everyday_table
kind: meshes
methods: [vmc]
mesh_dir: ../shared/objects/meshes
mass_catalog: ../shared/objects/catalog.csv
choice: scored
disposition: table
seed: 0
