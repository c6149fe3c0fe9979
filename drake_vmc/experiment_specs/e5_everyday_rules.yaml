# E5 everyday objects presented by the fixed rules
# (drake_vmc.objects.presentation.present_by_rules, choice: rules) instead
# of the default scored choice, at each mesh's catalog mass: the rules'
# record beside the choice's. Point mesh_dir at your object meshes.
name: e5_everyday_rules
kind: meshes
methods: [vmc]
mesh_dir: ../shared/objects/meshes
mass_catalog: ../shared/objects/catalog.csv
choice: rules
