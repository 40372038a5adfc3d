# SAM 3 layer of the segment GPU image: adds what the sam3 backend needs on top of
# docker/segment.Dockerfile (CUDA 12.6, torch 2.7, sam3 pinned, roomflow installed).
#
# The sam3 wheel lacks its BPE vocabulary (bpe_simple_vocab_16e6.txt.gz); open_clip_torch ships
# the same file and roomflow.segment.sam3_backend.find_bpe picks it up (or set param sam3_bpe).
# Weights are never downloaded (load_from_HF=False): mount a checkpoint at /models.
#
#   docker build -f docker/segment.Dockerfile -t roomflow/segment:latest .
#   docker build -f docker/segment/Dockerfile -t roomflow/segment:sam3 .
#   docker run --gpus all -v /models/sam3:/models:ro roomflow/segment:sam3 \
#       stage segment --in cameras=/data/cameras.json --in views=/data/views \
#       --param backend=sam3 --param sam3_checkpoint=/models/sam3.pt --out /data/segment
FROM roomflow/segment:latest

USER root
RUN pip install open_clip_torch \
 && python -c "from roomflow.segment.sam3_backend import find_bpe; print('bpe:', find_bpe())"
USER roomflow
