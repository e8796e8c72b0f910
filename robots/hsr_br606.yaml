# HSR-BR606 (Huashu Robot), offset-wrist 6R arm.
# Table I (MDH parameters) and Table II (joint ranges) of the source paper, as written there:
# lengths in millimetres, DH angles in radians, limits in degrees.  offsetik converts to
# metres and radians when it reads this file.
name: hsr_br606
convention: modified   # Craig: T = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i)
source: "An improved inverse kinematics solution for 6-DOF robot manipulators with offset wrists, Tables I and II"
dh_table:              # Table I: row i holds a_{i-1}, alpha_{i-1}, d_i
  units: {length: mm, angle: rad}
  rows:
    - {joint: 1, a: 0,   alpha: 0,     d: 0}
    - {joint: 2, a: 0,   alpha: pi/2,  d: 96}      # d2
    - {joint: 3, a: 726, alpha: 0,     d: 126.5}   # a2, d3
    - {joint: 4, a: 0,   alpha: pi/2,  d: 630.5}   # d4
    - {joint: 5, a: 0,   alpha: -pi/2, d: 91}      # d5: the wrist offset
    - {joint: 6, a: 0,   alpha: pi/2,  d: 122}     # d6
limits:                # Table II
  units: deg
  lower: [-155, 2, -218.5, -90, -96.5, -180]
  upper: [155, 178, 38.5, 90, 96.5, 180]
effort: 100.0          # not in the paper; placeholders the URDF format requires
velocity: 3.14
