# colcon reads this file when run from ros2_ws/ (see launch_scripts/setup,
# which adds the machine-specific CMake arguments on the command line).
build:
  base-paths:
    - ../src
  symlink-install: true
test:
  base-paths:
    - ../src
list:
  base-paths:
    - ../src
