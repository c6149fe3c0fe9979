# E5 everyday objects with the scored choice, quick: the first six meshes.
name: e5_everyday_scored_quick
kind: meshes
methods: [vmc]
mesh_dir: ../shared/objects/meshes
mesh_limit: 6
mass_catalog: ../shared/objects/catalog.csv
choice: scored
