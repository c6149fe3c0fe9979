# E5 everyday objects: every mesh in mesh_dir, weighing its catalog mass
# (mass_catalog), presented by the scored choice among its candidates
# (drake_vmc.objects.choice; e5_everyday_rules: by the fixed rules),
# planned on the chosen primitive and validated on the mesh itself
# (non-convex, rigid), and again on its convex hull (mesh_collision: both)
# to measure what the non-convex contact changes. Point mesh_dir at your
# object meshes (metres); the path is relative to the working directory.
name: e5_everyday
kind: meshes
methods: [vmc]
mesh_dir: ../shared/objects/meshes
mesh_collision: both
mass_catalog: ../shared/objects/catalog.csv
