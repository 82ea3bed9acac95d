# livesketch web app on a CUDA GPU.
#   docker build -t livesketch .
#   docker run --gpus all -p 7860:7860 -v livesketch-data:/data livesketch
# The Hugging Face cache (the ModelScope weights, about 5 GB, downloaded on first use) and the
# results behind the share links live on the /data volume, so both survive a new container.
FROM nvidia/cuda:12.8.1-cudnn-runtime-ubuntu24.04

# The CUDA build of the pinned torch; override for another CUDA version of the same release.
ARG TORCH_INDEX=https://download.pytorch.org/whl/cu128

ENV DEBIAN_FRONTEND=noninteractive \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    HF_HOME=/data/hf \
    PATH=/opt/venv/bin:$PATH

# libcairo2: cairosvg rasterises the GIF/MP4 frames (imageio-ffmpeg brings its own ffmpeg).
RUN apt-get update \
    && apt-get install -y --no-install-recommends python3 python3-venv libcairo2 \
    && rm -rf /var/lib/apt/lists/* \
    && python3 -m venv /opt/venv

WORKDIR /app
RUN pip install --index-url "${TORCH_INDEX}" torch==2.13.0
COPY requirements.txt pyproject.toml README.md ./
# torch==2.13.0 in requirements.txt is already met by the CUDA build above.
RUN pip install -r requirements.txt
# livesketch/webapp/static is a relative link to ../../static: COPY keeps it, static/ lands beside it.
COPY livesketch ./livesketch
COPY static ./static
COPY app.py ./
RUN pip install --no-deps -e .

VOLUME /data
EXPOSE 7860
CMD ["python", "app.py", "--host", "0.0.0.0", "--port", "7860", "--results-dir", "/data/results"]
