# The paper's nine features, one image row each, top row first (docs/pipeline.md item 1).
# name: the rows table's column; file and column: where each trial folder holds it;
# group: the visual scaler gives a group one common range; relative: made relative to the
# previous block's last row (a position); symbol: how figures and reports write it.
- {name: p_x, file: positions.txt, column: field.vector.x, group: displacement, relative: true, symbol: Δp_x}
- {name: p_y, file: positions.txt, column: field.vector.y, group: displacement, relative: true, symbol: Δp_y}
- {name: p_z, file: positions.txt, column: field.vector.z, group: displacement, relative: true, symbol: Δp_z}
- {name: F_x, file: forces.txt, column: field.wrench.force.x, group: force, relative: false, symbol: F_x}
- {name: F_y, file: forces.txt, column: field.wrench.force.y, group: force, relative: false, symbol: F_y}
- {name: F_z, file: forces.txt, column: field.wrench.force.z, group: force, relative: false, symbol: F_z}
- {name: u_x, file: f_ref.txt, column: field.vector.x, group: input, relative: false, symbol: u_x}
- {name: u_y, file: f_ref.txt, column: field.vector.y, group: input, relative: false, symbol: u_y}
- {name: u_z, file: f_ref.txt, column: field.vector.z, group: input, relative: false, symbol: u_z}
