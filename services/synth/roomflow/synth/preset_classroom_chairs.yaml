# Chair-dominant classroom (the paper's second room): 6.04 x 6.29 x 2.90 m, 47 chairs, 3 tables.
name: classroom-chairs
size: [6.04, 6.29, 2.90]
objects:
  - {category: table, procedural: {top_length: 1.4, top_width: 0.7, height: 0.75}, position: [3.02, 0.8]}
  - {category: table, procedural: {top_length: 1.0, top_width: 0.6, height: 0.74}, position: [0.9, 0.8]}
  - {category: table, procedural: {top_length: 1.0, top_width: 0.6, height: 0.74}, position: [5.14, 0.8]}
layouts:
  - kind: chair-rows
    region: {x0: 0.6, y0: 1.65, x1: 5.44, y1: 5.65}
    rows: 6
    chairs_per_row: 8
    count: 47
    chair_template: chair-sled
    facing: "-y"
vents:
  - {kind: supply, centre: [1.51, 1.57]}
  - {kind: supply, centre: [4.53, 1.57]}
  - {kind: supply, centre: [1.51, 4.72]}
  - {kind: supply, centre: [4.53, 4.72]}
  - {kind: exhaust, centre: [0.50, 0.35]}
  - {kind: exhaust, centre: [5.54, 5.94]}
openings:
  - {kind: door, wall: y0, s: 0.6, z0: 0.0, width: 0.9, height: 2.1}
  - {kind: window, wall: x0, s: 2.0, z0: 0.9, width: 1.4, height: 1.3}
  - {kind: window, wall: x0, s: 4.4, z0: 0.9, width: 1.4, height: 1.3}
markers_per_wall: 4
marker_size_m: 0.20
path: {lane_spacing_m: 1.2}
frames: 40
