# E5 from the table on the procedural shapes: each found lying on a plain
# table in a resting pose drawn with the poses' probabilities (seed), at
# its catalog mass; the records carry each shape's half (tune or test).
name: e5_procedural_table
kind: meshes
methods: [vmc]
mesh_dir: ../shared/procedural_objects/meshes
mass_catalog: ../shared/procedural_objects/catalog.csv
choice: scored
disposition: table
seed: 0
