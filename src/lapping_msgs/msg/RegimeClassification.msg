# Classification of the dynamic regime of the gear mesh over a window of simulated time.

std_msgs/Header header            # stamp: simulated time at the end of the classified window

# Regime codes
uint8 REGIME_INSUFFICIENT_DATA=0  # not enough strobes / samples to decide
uint8 REGIME_NO_SEPARATION=1      # teeth stay in contact (linear response, no impacts)
uint8 REGIME_PERIODIC_IMPACTS=2   # periodic motion with tooth separation / impacts
uint8 REGIME_QUASI_PERIODIC=3     # quasi-periodic motion (torus in the Poincare section)
uint8 REGIME_CHAOTIC=4            # chaotic motion (positive largest Lyapunov exponent)
uint8 REGIME_TRANSIENT=5          # still settling; not yet on an attractor

uint8 regime                      # one of the REGIME_* codes
string regime_name                # human-readable name of regime, e.g. "chaotic"
uint32 period                     # strobes, period of the periodic orbit (0 if none)

# Contact types
uint8 CONTACT_NONE=0              # no separation
uint8 CONTACT_SINGLE_SIDED=1      # separation with drive-side impacts only
uint8 CONTACT_DOUBLE_SIDED=2      # separation with drive-side and back-side impacts

uint8 contact_type                # one of the CONTACT_* codes
float64 drive_side_impacts_per_mesh_cycle   # 1/cycle, mean drive-side impacts per mesh cycle
float64 back_side_impacts_per_mesh_cycle    # 1/cycle, mean back-side impacts per mesh cycle

float64 lyapunov_exponent         # 1/s, largest Lyapunov exponent estimate
float64 lyapunov_fit_quality      # 1, R^2 of the divergence fit behind lyapunov_exponent
float64 zero_one_k                # 1, 0-1 test for chaos K statistic (NaN when not used)
float64 confidence                # 1, confidence in the classification, 0..1

float64 window_length             # s, simulated time covered by the classified window
float64 ultrasonic_amplitude      # N m, ultrasonic torque amplitude T_a during the window
float64 peak_force                # N, max |W| over the window
float64 rms_force                 # N, root mean square of W over the window
float64 crest_factor              # 1, peak_force / rms_force
float64 spectral_entropy          # 1, normalized spectral entropy of W, 0..1

string evidence                   # human-readable summary of the evidence for the decision
