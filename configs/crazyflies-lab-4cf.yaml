# Crazyswarm2 crazyflies.yaml for configs/lab-4cf-obstacles.toml (the robots section is what
# brswarm reads: enabled robots, matched to the agents by name; initial_position is
# where each drone sits on the floor before take-off). Give the Crazyswarm2 server the
# same file (ros2 launch crazyflie launch.py crazyflies_yaml_file:=...). Edit the URIs
# to your drones' radio addresses. The keys besides `robots` follow Crazyswarm2's own
# example at f6154e2 (docs/lab.md, section 2): untested against a real server.
fileversion: 3 # launch.py reads motion_capture.tracking only for fileversion >= 2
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
      tracking: "vendor" # Motive's rigid bodies, named as the robots (docs/lab.md, section 3)
    big_quad: false
    battery:
      voltage_warning: 3.8
      voltage_critical: 3.7
all:
  firmware_logging:
    enabled: true
    default_topics:
      status:
        frequency: 1 # /<name>/status at 1 Hz: brswarm check's radio items, battery-low, status-lost
  firmware_params:
    commander:
      enHighLevel: 1
    stabilizer:
      estimator: 2
      controller: 2
    locSrv:
      extPosStdDev: 1e-3
      extQuatStdDev: 0.5e-1
