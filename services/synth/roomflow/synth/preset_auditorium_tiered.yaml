# Tiered auditorium: 10 steps of 0.95 m x 0.25 m, 22 seats per step (220 seats), a stage area in front.
# Smaller than the paper's 30.0 x 29.0 x 12.9 m hall: the renderer's cost per frame does not depend on the
# room size, but covering a 30 x 29 m floor at the classrooms' frame spacing needs ~4x the frames, and SfM /
# NeRF / lifting on this 2-core machine scale with them. 15 x 12.5 x 5.5 m keeps >= 200 seats on >= 8 tiers.
name: auditorium-tiered
size: [15.0, 12.5, 5.5]
layouts:
  - kind: tier-seats
    tiers: 10
    start_y: 3.0
    depth_m: 0.95
    rise_m: 0.25
    seats_per_row: 22
    seat_pitch_m: 0.60
    aisle_m: 1.0
    seat_offset_m: 0.40
    chair_template: chair-sled
    facing: "-y"
objects:
  - {category: table, procedural: {top_length: 1.6, top_width: 0.7, height: 0.76}, position: [7.5, 1.4]}
  - {category: table, procedural: {top_length: 0.8, top_width: 0.8, height: 0.76}, position: [3.0, 1.4]}
  - {category: table, procedural: {top_length: 0.8, top_width: 0.8, height: 0.76}, position: [12.0, 1.4]}
yaw_jitter_deg: 3.0
position_jitter_m: 0.015
vents:
  - {kind: supply, centre: [3.75, 2.5]}
  - {kind: supply, centre: [7.5, 2.5]}
  - {kind: supply, centre: [11.25, 2.5]}
  - {kind: supply, centre: [3.75, 8.5]}
  - {kind: supply, centre: [7.5, 8.5]}
  - {kind: supply, centre: [11.25, 8.5]}
  - {kind: exhaust, centre: [0.5, 0.35]}
  - {kind: exhaust, centre: [14.5, 12.15]}
openings:
  - {kind: door, wall: x0, s: 1.5, z0: 0.0, width: 1.2, height: 2.2}
  - {kind: door, wall: x1, s: 11.0, z0: 0.0, width: 1.2, height: 2.2}
markers:
  - {id: 0, wall: y0, s: 5.0, z: 2.6, size_m: 0.30}
  - {id: 1, wall: y0, s: 10.0, z: 2.6, size_m: 0.30}
markers_per_wall: 4
marker_size_m: 0.25
monitors: [[7.5, 2.0], [7.5, 6.5], [7.5, 11.0]]
path: {lane_spacing_m: 1.2}
frames: 96
