# paper-regimes: the default scenario, where the paper's sequence of regimes appears.
#
# The table, but J1 and J2 scaled by one common factor (4.785e-4) to the modal
# inertia of the tooth region, so that the 21 kHz ultrasonic torque sits at
# Omega = 0.70 of the mesh natural frequency (30.0 kHz). Fm and Fa/T_a depend
# only on the ratio J1/J2 and are the table's. The transmission error is a sine
# of 2.5 um at the mesh frequency f_a/32 = 656.25 Hz (about 1230 rpm of the
# 32-tooth member), so one strobe period is one mesh cycle (32 ultrasonic cycles).
# Then: T_a = 0 no separation; T_a = 10 N m periodic (one mesh cycle) with
# drive-side impacts; T_a = 16.5 N m chaos with back-side impacts.
/**:
  ros__parameters:
    teeth_1: 32
    teeth_2: 25
    damping_ratio: 0.04
    mesh_stiffness: 3.12e+7     # N/m
    r1: 0.0384                  # m
    r2: 0.0300                  # m
    backlash: 0.05e-3           # m
    j1: 2.3925e-6               # kg m^2, 0.0050 x 4.785e-4
    j2: 1.7226e-6               # kg m^2, 0.0036 x 4.785e-4
    mean_torque: 4.0            # N m
    ultrasonic_frequency: 21000.0   # Hz
    ultrasonic_amplitude: 0.0   # N m
    te_kind: sine
    te_amplitude: 2.5e-6        # m
    mesh_frequency: 656.25      # Hz, f_a / 32
    steps_per_period: 100
