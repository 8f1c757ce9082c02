# paper-scenario: the paper's route to chaos, 3 s of simulated time per amplitude.
# Each step holds the ultrasonic amplitude T_a (N m) for its duration (s, simulated).
steps:
  - {amplitude: 0.0, duration: 3.0}     # linear periodic: no separation
  - {amplitude: 10.0, duration: 3.0}    # periodic with drive-side impacts
  - {amplitude: 16.5, duration: 3.0}    # chaotic, impacts on both flanks
