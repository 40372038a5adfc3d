# The issue-6 accuracy conditions, run through the real stage chain: oracle poses, the oracle dense
# cloud (truth depth with 3 mm noise and 5% floaters, every 4th pixel of 600 px views) and the oracle
# segmenter's default corruption; segment -> lift -> instance -> fit as in any run.
#   .venv/bin/roomflow run CAPTURE --out OUT --config services/fit/accuracy_chain.yaml
backends: {sfm: oracle, nerf: oracle, segment: oracle}
params:
  sfm: {rig: {size_px: 600}}
  nerf: {oracle: {pixel_stride: 4, noise_m: 0.003, floater_share: 0.05}}
until: fit
