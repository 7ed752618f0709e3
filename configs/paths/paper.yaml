# The paper's six-segment closed loop (eq. 20-22), converted from mm to m.
# P0(0,0,300) -> P1(100,0,300) -> P2(100,0,200) -> P3(0,-100,200) -> P4(-100,0,200)
#   -> P5(-100,0,300) -> P0, in 80 s. The arc P2 -> P3 -> P4 is centred on (0, 0, 200 mm),
#   traversed clockwise seen from above (rotation about -Z), at constant angular rate pi/40 rad/s.
name: paper
start_m: [0.0, 0.0, 0.3]
segments:
  - {type: line, to_m: [0.1, 0.0, 0.3], duration_s: 10.0}     # P0 -> P1
  - {type: line, to_m: [0.1, 0.0, 0.2], duration_s: 10.0}     # P1 -> P2
  - {type: arc, to_m: [0.0, -0.1, 0.2], center_m: [0.0, 0.0, 0.2], axis: [0.0, 0.0, -1.0], duration_s: 20.0}  # P2 -> P3
  - {type: arc, to_m: [-0.1, 0.0, 0.2], center_m: [0.0, 0.0, 0.2], axis: [0.0, 0.0, -1.0], duration_s: 20.0} # P3 -> P4
  - {type: line, to_m: [-0.1, 0.0, 0.3], duration_s: 10.0}    # P4 -> P5
  - {type: line, to_m: [0.0, 0.0, 0.3], duration_s: 10.0}     # P5 -> P0
