# Mixed-furniture classroom (the paper's first room): 5.71 x 7.22 x 2.90 m, 32 chairs, 17 tables,
# 4 supply diffusers, 2 exhausts at opposite corners, 16 markers (4 per wall), 22 seated + 3 standing
# occupants in the truth (not drawn: the paper added mannequins in the editor).
name: classroom-mixed
size: [5.71, 7.22, 2.90]
objects:
  - category: table
    procedural: {top_length: 1.4, top_width: 0.7, height: 0.75}
    position: [2.0, 0.8]
    yaw_deg: 0
layouts:
  - kind: table-rows
    region: {x0: 0.75, y0: 2.0, x1: 4.96, y1: 6.05}
    rows: 4
    tables_per_row: 4
    table: {top_length: 1.1, top_width: 0.5, height: 0.74}
    chairs_per_table: 2
    chair_template: chair-four-leg
    facing: "-y"
vents:
  - {kind: supply, centre: [1.43, 1.80]}
  - {kind: supply, centre: [4.28, 1.80]}
  - {kind: supply, centre: [1.43, 5.40]}
  - {kind: supply, centre: [4.28, 5.40]}
  - {kind: exhaust, centre: [0.50, 0.35]}
  - {kind: exhaust, centre: [5.21, 6.87]}
openings:
  - {kind: door, wall: y0, s: 0.8, z0: 0.0, width: 0.9, height: 2.1}
  - {kind: window, wall: x1, s: 1.8, z0: 0.9, width: 1.4, height: 1.3}
  - {kind: window, wall: x1, s: 5.0, z0: 0.9, width: 1.4, height: 1.3}
markers_per_wall: 4
marker_size_m: 0.20
occupants:
  seated: 22
  standing: [[3.3, 1.4, -90], [4.6, 0.9, 90], [0.6, 1.0, 45]]
path: {lane_spacing_m: 1.2}
frames: 40
