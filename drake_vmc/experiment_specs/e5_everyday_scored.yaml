# E5 everyday objects with the scored choice of presentation
# (drake_vmc.objects.choice, choice: scored): every candidate of the
# presentation registry planned and measured on the mesh's points, the
# cheapest that stands and is reached tried, at each mesh's catalog mass.
# Point mesh_dir at your object meshes.
name: e5_everyday_scored
kind: meshes
methods: [vmc]
mesh_dir: ../shared/objects/meshes
mass_catalog: ../shared/objects/catalog.csv
choice: scored
