# The demo's run config (`roomflow demo`, or `roomflow run CAPTURE --config demo`): backends and
# sizes that keep the demo within minutes on 2 cores.
backends: {sfm: colmap, nerf: stereo, segment: oracle}
params:
  sfm: {rig: {size_px: 480}}
  # a sparse capture (24 frames, 480 px views): more neighbour pairs, single-map voxels, stricter
  # pair checks (measured on classroom-mixed: 0.88 M points, chairs 27/32 found vs 14/32 with the
  # stage defaults, which are tuned for 40 frames of 800 px views)
  # issue 16, auditorium (frames 1.55 m apart along a lane, walls 4-12 m away): baselines up to 2 m (lane neighbours
  # at 1.55 m were all over the old 1.5 m cap); the sparse check never asks for under 1 px of disparity (2 % of 6 m
  # is 0.6 px at 480 px); depth kept only where Z^2 * 0.5 px / (f B) <= 2 cm (far walls come from nearer pairs)
  # issue 16, nerf v7: plain stereo (no consistency_views) stays the demo's backend. Measured on make demo's upstream:
  # its >= 3-view check gives 95 % within 2 cm but keeps 5 k seat/top points of 75 k (24 frames: a seat is seen by one
  # pair), and fit then finds 13 of 32 chairs and 1 of 17 tables; multiview: 83.5 % within 2 cm, seat/top 0.05x
  # issue 16, nerf v9: dense views re-cut at 720 px from the 3072 px frames with SfM's poses (SfM stays at 480 px);
  # measured on classroom-mixed (3072 px, 24 frames): 720 px 86.6 % within 2 cm before the plane projection, 113 k
  # seat/top points, 58 s; 960 px 82.8 %, 76 k, 80 s
  nerf: {view_size_px: 720, stereo: {min_maps: 1, neighbours: 4, min_checks: 8, check_tolerance: 0.02, min_agree_share: 0.85,
                  max_baseline_m: 2.0, check_min_disparity_px: 1.0, max_depth_error_m: 0.02}}
  # SIMPLE cap 500: an empty room converges (SIMPLEC relaxation 0.9; classroom truth: 379 iterations); the furnished
  # one does not settle on this coarse mesh and is averaged over iterations 301-500, which is still too short at
  # its monitor (measured: the window's halves differ 53 %, recorded not converged, red); about +1 min over the old
  # 300 cap (0.25 CPU s per iteration on the demo's 100 k-cell furnished mesh)
  # 2 MPI ranks (the demo machine's 2 cores): the furnished room's 129 k cells, 100 SIMPLE iterations 45.2 s serial,
  # 23.7 s on 2 ranks (scalar 7.5 -> 3.6 s); without it the furnished solve alone took 224 s of the demo's 465 s
  solve: {iterations: 500, ranks: 2, convergence: {average_window: 200}, end_time_constants: 3.0,
          steps_per_time_constant: 60}
configurations: [empty, "chairs+tables"]
mesh_preset: coarse
