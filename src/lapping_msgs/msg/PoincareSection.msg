# Stroboscopic Poincare section: the state sampled once per common period of the
# mesh excitation and the ultrasonic excitation.
# Strobe k is at simulated time first_strobe_time + k * strobe_period.

std_msgs/Header header            # stamp: simulated time of the first strobe in this message

uint64 sequence                   # message number (1, 2, ...), consecutive; use it to detect gaps
float64 strobe_period             # s, common period of mesh and ultrasonic excitation
float64 first_strobe_time         # s, simulated time of the first strobe in this message

float64[] x                       # 1, nondimensional deflection delta / b at each strobe
float64[] x_dot                   # 1, nondimensional rate dx/dtau at each strobe
float64[] deflection              # m, dynamic transmission error delta at each strobe
float64[] deflection_rate         # m/s, d(delta)/dt at each strobe
