# E5 from the table on the procedural shapes, quick: the first six.
name: e5_procedural_table_quick
kind: meshes
methods: [vmc]
mesh_dir: ../shared/procedural_objects/meshes
mesh_limit: 6
mass_catalog: ../shared/procedural_objects/catalog.csv
choice: scored
disposition: table
seed: 0
