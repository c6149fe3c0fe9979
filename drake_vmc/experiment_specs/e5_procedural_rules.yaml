# E5 on the procedural shapes presented by the fixed rules (choice: rules)
# instead of the default scored choice, each at its catalog mass; the
# records carry each shape's half (tune or test).
name: e5_procedural_rules
kind: meshes
methods: [vmc]
mesh_dir: ../shared/procedural_objects/meshes
mass_catalog: ../shared/procedural_objects/catalog.csv
choice: rules
