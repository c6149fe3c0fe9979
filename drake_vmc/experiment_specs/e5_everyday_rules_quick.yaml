# E5 everyday objects by the fixed rules, quick: the first six meshes.
name: e5_everyday_rules_quick
kind: meshes
methods: [vmc]
mesh_dir: ../shared/objects/meshes
mesh_limit: 6
mass_catalog: ../shared/objects/catalog.csv
choice: rules
