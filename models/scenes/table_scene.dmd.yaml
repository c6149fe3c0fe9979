# UR10e + coupled hand with a table in front of the arm (top at z = 0).
directives:
- add_directives:
    file: package://drake_vmc/scenes/ur10e_hand.dmd.yaml
- add_model:
    name: table
    file: package://drake_vmc/scenes/table.sdf
- add_weld:
    parent: world
    child: table::table_top
    X_PC:
      translation: [0.75, 0.0, 0.0]
