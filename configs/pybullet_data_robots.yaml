# Real robots of pybullet_data as `robots:` entries: copy one into your config's `robots:`.
# tests/test_robots.py drives both through config and benchmarks/robots.py times them next to
# the generated robots: run it before planning a full dataset with a robot of your own.
# The Husky's wheels collide as cylinders, and pybullet's cylinder-heightfield contact is slow
# (a real-time factor of 1.3 to 2.0, against the Pioneer's 20 to 26): `wheel_collision: sphere`
# loads them as spheres of their radius, which roll alike and simulate 8 times as fast (15.7).
robots:
  # Clearpath's Husky (a box and four wheel cylinders; mesh visuals), its wheels turned at a fixed speed
  husky:
    kind: urdf
    urdf: husky/husky.urdf          # absolute, relative to the workdir, or to pybullet_data
    sensor_link: base_link
    controller:
      type: wheels
      speed: 0.3                    # m/s at the wheel rim (radius from the wheels' collision shapes)
      force: 30                     # N m per wheel
      joints: {front_left_wheel: 1, front_right_wheel: 1, rear_left_wheel: 1, rear_right_wheel: 1}
  # Unitree's A1 trotting: diagonal legs together, the thigh sweeping back in stance (positive
  # pitch moves the foot back), the calf folding in swing
  a1:
    kind: urdf
    urdf: a1/a1.urdf
    sensor_link: trunk
    controller:
      type: gait
      frequency: 2.5                # Hz
      duty: 0.6                     # share of the period in stance
      force: 30                     # N m per joint
      gain: 0.5                     # position gain of the joint motors
      joints:
        FR_hip_joint: {offset: 0.0}
        FR_upper_joint: {offset: 0.8, amplitude: -0.3, phase: 0.0, shape: stance}
        FR_lower_joint: {offset: -1.6, amplitude: -0.5, phase: 0.0, shape: lift}
        RL_hip_joint: {offset: 0.0}
        RL_upper_joint: {offset: 0.8, amplitude: -0.3, phase: 0.0, shape: stance}
        RL_lower_joint: {offset: -1.6, amplitude: -0.5, phase: 0.0, shape: lift}
        FL_hip_joint: {offset: 0.0}
        FL_upper_joint: {offset: 0.8, amplitude: -0.3, phase: 0.5, shape: stance}
        FL_lower_joint: {offset: -1.6, amplitude: -0.5, phase: 0.5, shape: lift}
        RR_hip_joint: {offset: 0.0}
        RR_upper_joint: {offset: 0.8, amplitude: -0.3, phase: 0.5, shape: stance}
        RR_lower_joint: {offset: -1.6, amplitude: -0.5, phase: 0.5, shape: lift}
