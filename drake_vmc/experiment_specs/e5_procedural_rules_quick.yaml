# E5 on the procedural shapes by the fixed rules, quick: the first six of
# the tune half.
name: e5_procedural_rules_quick
kind: meshes
methods: [vmc]
mesh_dir: ../shared/procedural_objects/meshes
mass_catalog: ../shared/procedural_objects/catalog.csv
split: tune
mesh_limit: 6
choice: rules
