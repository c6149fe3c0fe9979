# E5 on procedural shapes: 281 abstract shapes of one generator (the union
# of a few convex pieces, 3-15 cm), each presented by the scored choice
# (drake_vmc.objects.choice; e5_procedural_rules: by the fixed rules),
# planned and validated on the mesh itself with its catalog mass. The records carry
# each object's half (tune or test, drake_vmc.experiments.specs.split_of);
# the report gives both. Point mesh_dir and mass_catalog at your copy.
name: e5_procedural
kind: meshes
methods: [vmc]
mesh_dir: ../shared/procedural_objects/meshes
mass_catalog: ../shared/procedural_objects/catalog.csv
