# paper-table: the reference paper's parameter table, exactly.
#
# What the table lacks is chosen here and marked "not in the table": the
# transmission error is a sine of 2.5 um at a 200 Hz mesh frequency.
# With these values the mesh natural frequency is 656.24 Hz, so the 21 kHz
# ultrasonic torque sits at Omega = 32: far above resonance, it moves the mesh
# by nanometres and the teeth never separate, whatever T_a from 0 to 16.5 N m.
# The paper's regimes need the tooth-region inertias of paper-regimes.yaml.
/**:
  ros__parameters:
    teeth_1: 32                 # z1 (the table's "gear teeth")
    teeth_2: 25                 # z2 (the table's "pinion teeth")
    damping_ratio: 0.04         # zeta
    mesh_stiffness: 3.12e+7     # k_m, N/m
    r1: 0.0384                  # r_1nt, m
    r2: 0.0300                  # r_2nt, m
    backlash: 0.05e-3           # b, half backlash, m
    j1: 0.0050                  # J1, kg m^2 (the table's "gear" line)
    j2: 0.0036                  # J2, kg m^2 (the table's "pinion" line)
    mean_torque: 4.0            # T_m, N m
    ultrasonic_frequency: 21000.0   # f_a, Hz
    ultrasonic_amplitude: 0.0   # T_a at start, N m
    te_kind: sine               # not in the table
    te_amplitude: 2.5e-6        # m, not in the table
    mesh_frequency: 200.0       # Hz, not in the table
    steps_per_period: 100
