# config/spatial.yaml with a second, identical tri-pendulum unit swinging in the y-z plane
# (absorber.heading + 90 deg): wind from 45 deg, both axes protected. The arms are the default
# unit's (tuned for one unit at 20 m), not retuned for the second unit's extra mass on the
# payload. Docs: docs/ros_interface.md, "Spatial mode". Start it with
# `sim --config spatial_two_units`.
/**:                                  # applies to the node in any namespace, under any name
  ros__parameters:
    model:
      spatial: true                   # the spatial model: swing in both horizontal axes
    gravity: 9.81                     # m/s^2
    payload:
      mass: 5000.0                    # kg, payload + hook + cage (m, without the absorber)
      cable_length: 20.0              # m, suspension point to the cage at start (l1)
      damping: 33000.0                # N m s/rad, c1: about 1 % of critical for the swing
      initial_angle: 0.0              # rad, at start and after reset
    absorber:
      kind: tri_pendulum              # three masses on rigid arms, 120 deg apart
      arm_mass: 300.0                 # kg per arm (M); mu = M/(m + 3M) = 0.051
      side_arm_length: 2.0            # m, h2 of the two upper masses; eta = l1/h2 = 10
      arm_length: 2.787               # m, h1 of the lower mass: corrected Den Hartog at 20 m
                                      #   (gamma = h1/h2 = 1.39; the paper's Eq 27 gives 1.35)
      damping: 181.0                  # N m s/rad, c2 of the bearing: Den Hartog optimum
      damping_mode: relative          # a damper in the bearing between cage and absorber
      heading: 0.0                    # rad, the unit swings in the x-z plane (the trolley's)
      second_unit: true               # a second, identical unit in the y-z plane
      locked: false                   # must stay false: the spatial model has no locked absorber
    force:
      amplitude: 80.0                 # N, wind-like side force on the payload (f1 = 0.0014)
      frequency: 0.70                 # rad/s, at the swing resonance sqrt(g/l) = 0.700 rad/s
      phase: 0.0                      # rad
      direction: horizontal           # horizontal (wind) or follower (the paper's)
      heading: 0.785398               # rad, wind from 45 deg: from +x towards +y (REP 103)
    hoist:
      target_length: 20.0             # m, the hoist_length topic sets it at run time
      min_length: 5.0                 # m
      max_length: 40.0                # m
      max_speed: 0.5                  # m/s
      max_acceleration: 0.3             # m/s^2
    trolley:
      max_speed: 1.0                  # m/s, suspension/cmd_vel linear.x is held to it
      max_acceleration: 0.5           # m/s^2
    bridge:
      max_speed: 1.0                  # m/s, linear.y (out of the planar model's swing plane)
      max_acceleration: 0.3           # m/s^2
    travel:
      command_timeout: 0.5            # s, then trolley and bridge brake to a stop (0: never)
    tuning:
      mode: manual                    # manual | den_hartog | optimal | paper_den_hartog
      source: commanded               # commanded | measured (the estimator's effective length)
      mass_speed: 0.05                # m/s, how fast the arm mass moves when retuning
      mass_acceleration: 0.5          # m/s^2, its acceleration limit
      length_step: 0.5                # m, retune grid: evaluated every 0.5 m, interpolated between
    amplitude:
      estimator: peak                 # peak | rms, over the window below
      window: 12.0                    # s of simulated time, above one swing period (9 s)
    limits:
      payload_amplitude: 0.05         # rad, diagnostics warn above (2.9 deg, 1 m at 20 m)
      absorber_amplitude: 0.6         # rad, the absorber's clearance (34 deg)
      max_swing_angle: 1.4            # rad, beyond this the run counts as diverged
      external_force: 1.0e+6          # N, largest accepted on external_force
      suspension_acceleration: 20.0   # m/s^2, largest accepted on suspension/acceleration
      future_stamp: 0.5               # s, how far a command stamp may lie in the future
    estimator:                        # the measured sway of a real crane (docs/identification.md)
      enabled: false                  # true: subscribe to topic, publish estimator/estimate
      topic: measured/sway            # the measured payload swing
      message_type: JointState        # JointState | Imu (orientation: rotation about y)
      joint: payload_swing            # JointState: the joint holding the swing angle
      sample_period: 0.5              # s, bins averaged before the fit
      window: 600.0                   # s, forgetting time constant of the fit
      publish_rate: 2.0               # Hz, estimator/estimate
    step: 0.005                       # s, RK4 sub-step (integrate.DEFAULT_STEP)
    loop_rate: 100.0                  # Hz, timer that advances the simulation (2 sub-steps a tick)
    real_time_factor: 1.0             # 1.0: live
    as_fast_as_possible: false        # true: batch runs, ignores real_time_factor
    max_catch_up: 0.25                # s of wall time one tick makes up for at most
    afap_budget: 0.85                 # fraction of a tick spent integrating when as fast as possible
    publish_clock: false              # true: publish /clock, stamps in simulated time
    publish:
      rate: 100.0                     # Hz, joint_states
      position_rate: 20.0             # Hz, payload/position
      amplitude_rate: 10.0            # Hz, the three swing_amplitude topics
      marker_rate: 10.0               # Hz, markers (0: off)
      diagnostics_rate: 1.0           # Hz
      status_period: 5.0              # s, console status line (0: off)
      frame_id: ''                    # '' gives <namespace>/suspension
      crane_frame_id: ''              # '' gives <namespace>/crane (suspension/position)
    description:
      state_publisher: ''             # node whose robot_description follows the URDF; '': none
    foxglove:
      port: 0                         # Foxglove WebSocket server (needs foxglove-sdk); 0: off
      host: 127.0.0.1                 # 0.0.0.0: every interface
    record:
      enabled: false                  # true: record a bag from the start
      directory: ''                   # '' gives ./bags
