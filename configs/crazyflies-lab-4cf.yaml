# Crazyswarm2 crazyflies.yaml for configs/lab-4cf-obstacles.toml (the robots section is what
# brswarm reads: enabled robots, matched to the agents by name; initial_position is
# where each drone sits on the floor before take-off). Give the Crazyswarm2 server the
# same file (ros2 launch crazyflie launch.py crazyflies_yaml_file:=...). Edit the URIs
# to your drones' radio addresses.
robots:
  cf1:
    enabled: true
    uri: radio://0/80/2M/E7E7E7E711
    initial_position: [-1.2, -2.1, 0.0]
    type: cf21
  cf2:
    enabled: true
    uri: radio://0/80/2M/E7E7E7E712
    initial_position: [-0.4, -2.1, 0.0]
    type: cf21
  cf3:
    enabled: true
    uri: radio://0/80/2M/E7E7E7E713
    initial_position: [0.4, -2.1, 0.0]
    type: cf21
  cf4:
    enabled: true
    uri: radio://0/90/2M/E7E7E7E714
    initial_position: [1.2, -2.1, 0.0]
    type: cf21
robot_types:
  cf21:
    motion_capture:
      tracking: "librigidbodytracker"
      marker: default_single_marker
      dynamics: default
    big_quad: false
    battery:
      voltage_warning: 3.8
      voltage_critical: 3.7
all:
  firmware_params:
    commander:
      enHighLevel: 1
    stabilizer:
      estimator: 2
      controller: 2
    locSrv:
      extPosStdDev: 1e-3
      extQuatStdDev: 0.5e-1
