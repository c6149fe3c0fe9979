# E5 from the table, quick: the first six meshes.
name: e5_everyday_table_quick
kind: meshes
methods: [vmc]
mesh_dir: ../shared/objects/meshes
mesh_limit: 6
mass_catalog: ../shared/objects/catalog.csv
choice: scored
disposition: table
seed: 0
