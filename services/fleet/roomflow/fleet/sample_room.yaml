# The sample campus's base room (a synth RoomSpec as data): 3 x 3.5 x 2.6 m, one table with two
# chairs, two loose chairs, one supply and one exhaust; roomflow.fleet.samples grows it per room.
name: sample
size: [3.0, 3.5, 2.6]
layouts:
  - kind: table-rows
    region: {x0: 1.5, y0: 1.6, x1: 1.5, y1: 1.6}
    rows: 1
    tables_per_row: 1
    table: {top_length: 1.1, top_width: 0.5, height: 0.74}
    chairs_per_table: 2
    chair_template: chair-four-leg
    facing: "-y"
objects:
  - {category: chair, template_id: chair-four-leg, position: [1.225, 1.055], yaw_deg: 90}
  - {category: chair, template_id: chair-sled, position: [1.80, 1.03], yaw_deg: 95}
vents:
  - {kind: supply, centre: [0.9, 0.9]}
  - {kind: exhaust, centre: [2.4, 3.0]}
openings:
  - {kind: door, wall: y1, s: 0.7, z0: 0.0, width: 0.9, height: 2.05}
  - {kind: window, wall: x1, s: 1.2, z0: 0.9, width: 1.0, height: 1.1}
markers_per_wall: 1
marker_size_m: 0.20
path: {lane_spacing_m: 1.0, margin_m: 0.7}
frames: 6
