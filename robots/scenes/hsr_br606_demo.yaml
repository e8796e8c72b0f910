# A cell for the HSR-BR606 (offsetik's collision demo): a table in front of the arm and a
# post beside it.  Metres and radians, in the arm's base frame (see offsetik.collision).
obstacles:
  - name: table
    box: [0.8, 1.2, 0.05]                  # edge lengths x y z
    pose: {xyz: [0.95, 0.0, -0.125], rpy: [0, 0, 0]}
  - name: post
    cylinder: [0.06, 1.2]                  # radius, length along z
    pose: {xyz: [0.55, -0.45, 0.45]}
