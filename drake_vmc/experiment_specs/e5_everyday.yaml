# E5 everyday objects: every mesh in mesh_dir, weighing its catalog mass
# (mass_catalog), its primitive fitted
# (drake_vmc.objects.fitting), planned on it and validated on the mesh itself
# (non-convex, rigid), and again on its convex hull (mesh_collision: both)
# to measure what the non-convex contact changes. Point mesh_dir at your
# object meshes (metres); the path is relative to the working directory.
name: e5_everyday
kind: meshes
methods: [vmc]
mesh_dir: ../shared/objects/meshes
mesh_collision: both
mass_catalog: ../shared/objects/catalog.csv
