# E5, quick: the first six meshes of the folder.
name: e5_everyday_quick
kind: meshes
methods: [vmc]
mesh_dir: ../shared/objects/meshes
mesh_limit: 6
mass_catalog: ../shared/objects/catalog.csv
