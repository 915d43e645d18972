# The paper's nine features and the two joint velocities of the arm that carries the pusher
# (the simulator's joint_states.txt): L = 11 rows. Keys as in paper.yaml; the joint
# velocities are one visual-scaler group of their own.
- {name: p_x, file: positions.txt, column: field.vector.x, group: displacement, relative: true, symbol: Δp_x}
- {name: p_y, file: positions.txt, column: field.vector.y, group: displacement, relative: true, symbol: Δp_y}
- {name: p_z, file: positions.txt, column: field.vector.z, group: displacement, relative: true, symbol: Δp_z}
- {name: F_x, file: forces.txt, column: field.wrench.force.x, group: force, relative: false, symbol: F_x}
- {name: F_y, file: forces.txt, column: field.wrench.force.y, group: force, relative: false, symbol: F_y}
- {name: F_z, file: forces.txt, column: field.wrench.force.z, group: force, relative: false, symbol: F_z}
- {name: u_x, file: f_ref.txt, column: field.vector.x, group: input, relative: false, symbol: u_x}
- {name: u_y, file: f_ref.txt, column: field.vector.y, group: input, relative: false, symbol: u_y}
- {name: u_z, file: f_ref.txt, column: field.vector.z, group: input, relative: false, symbol: u_z}
- {name: qd_1, file: joint_states.txt, column: field.velocity0, group: joint_velocity, relative: false, symbol: q̇_1}
- {name: qd_2, file: joint_states.txt, column: field.velocity1, group: joint_velocity, relative: false, symbol: q̇_2}
