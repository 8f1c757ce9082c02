# One chunk of the dynamic lapping force W between pinion and gear.
# Samples are uniformly spaced: sample k is at header.stamp + k * sample_period.

std_msgs/Header header            # stamp: simulated time of the first sample in this chunk

uint64 sequence                   # chunk number (1, 2, ...), consecutive; use it to detect gaps
float64 sample_period             # s, time between consecutive samples in force[]
float64 ultrasonic_amplitude      # N m, ultrasonic torque amplitude T_a in force during the chunk

float64[] force                   # N, dynamic lapping force W samples

# Per-chunk statistics, computed on every integration step (not only on the published samples).
float64 peak_force                # N, max |W| over the chunk
float64 rms_force                 # N, root mean square of W over the chunk
float64 min_deflection            # m, minimum dynamic transmission error delta over the chunk
float64 max_deflection            # m, maximum dynamic transmission error delta over the chunk
uint32 drive_side_impacts         # count, drive-side tooth impacts (re-contacts) in the chunk
uint32 back_side_impacts          # count, back-side tooth impacts in the chunk
