# E5 on the procedural shapes with the scored choice of presentation
# (drake_vmc.objects.choice, choice: scored), each at its catalog mass; the
# records carry each shape's half (tune or test).
name: e5_procedural_scored
kind: meshes
methods: [vmc]
mesh_dir: ../shared/procedural_objects/meshes
mass_catalog: ../shared/procedural_objects/catalog.csv
choice: scored
