# The GPU image: CUDA runtime, Python 3.11, headless rendering (EGL for MuJoCo, Vulkan for
# SAPIEN), the project installed by scripts/install.sh (the script `make setup` runs) from
# requirements/lock.txt (+ lock-cuda.txt for torch's CUDA wheels), and the ManiSkill assets
# downloaded at build time.
#   make image                    (scripts/image.sh: docker or podman, focus-repro:<version>)
# torch 2.13.0's Linux wheel is a CUDA 13.0 build: it pins cuda-toolkit 13.0.3 and the
# nvidia-*-cu13 wheels (pinned in lock-cuda.txt), which bring the CUDA libraries; the base image
# supplies a matching CUDA 13.0 user space. Override BASE_IMAGE with --build-arg if your
# cluster's driver needs another (CUDA 13.0 needs driver >= 580), or name a Debian 12 base
# (scripts/debian_base.sh) where no registry can be reached.
ARG BASE_IMAGE=nvidia/cuda:13.0.1-runtime-ubuntu22.04
FROM ${BASE_IMAGE}
# `skip` where the ManiSkill asset host cannot be reached: the image's label then says so.
ARG MANISKILL_ASSETS=download

ENV DEBIAN_FRONTEND=noninteractive \
    PYTHON=python3.11 \
    VENV=/opt/venv \
    PATH=/opt/venv/bin:${PATH} \
    MUJOCO_GL=egl \
    PYOPENGL_PLATFORM=egl \
    NVIDIA_DRIVER_CAPABILITIES=all \
    MS_ASSET_DIR=/opt/maniskill \
    MS_SKIP_ASSET_DOWNLOAD_PROMPT=1
LABEL org.focus-repro.maniskill-assets=${MANISKILL_ASSETS}

# Python 3.11, the tools the install script uses, and a C compiler (evdev, a dependency of
# robosuite's, is built from its sdist). The base's own python3.11 where it has
# one (Debian 12: 3.11.2); deadsnakes only where it has none, or a pre-release (Ubuntu 22.04).
RUN apt-get update \
    && apt-get install -y --no-install-recommends ca-certificates make gcc libc6-dev \
    && candidate=$(apt-cache policy python3.11 | sed -n 's/^ *Candidate: //p') \
    && if [ -z "$candidate" ] || [ "$candidate" = "(none)" ] \
        || dpkg --compare-versions "$candidate" lt 3.11.2; then \
        apt-get install -y --no-install-recommends gnupg software-properties-common \
        && add-apt-repository -y ppa:deadsnakes/ppa \
        && apt-get update; \
    fi \
    && apt-get install -y --no-install-recommends python3.11 python3.11-venv python3.11-dev \
    && rm -rf /var/lib/apt/lists/*

WORKDIR /opt/focus
# System libraries first (rarely change), with the same script as `make setup`.
COPY scripts/install.sh scripts/install.sh
COPY scripts/lib/apt_archive.sh scripts/lib/apt_archive.sh
RUN scripts/install.sh system && rm -rf /var/lib/apt/lists/*

# Loader manifests for the NVIDIA driver's Vulkan (SAPIEN) and EGL (MuJoCo) libraries. The
# libraries come from the host (`apptainer --nv`, or the NVIDIA container runtime), but these
# manifests often do not, or land where SAPIEN does not look; without them both renderers
# fall back to the CPU (lavapipe, llvmpipe).
COPY docker/nvidia/nvidia_icd.json /usr/share/vulkan/icd.d/nvidia_icd.json
COPY docker/nvidia/10_nvidia.json /usr/share/glvnd/egl_vendor.d/10_nvidia.json

# The project from the lock file, then the assets: the YCB set and faucet model 5007. Where
# scripts/image.sh mounted the host's pip configuration (podman), pip installs from the same
# indexes as `make setup` there. TORCH=cuda (`make image TORCH=cuda`, which leaves out that
# configuration's local wheel folders) fails the build unless torch is a CUDA build. With no
# cache, pip leaves no copy of the wheels it downloads (2.7 GB for the CUDA build) in the layer.
ARG TORCH=any
COPY . .
RUN if [ -f /run/host-pip/conf/pip.conf ]; then export PIP_CONFIG_FILE=/run/host-pip/conf/pip.conf; fi \
    && PIP_NO_CACHE_DIR=1 scripts/install.sh python \
    && if [ "$TORCH" = cuda ]; then python -c 'import sys, torch; sys.exit(None if torch.version.cuda \
        else f"TORCH=cuda, but torch {torch.__version__} is not a CUDA build")'; fi
RUN if [ "$MANISKILL_ASSETS" = skip ]; then \
        mkdir -p "$MS_ASSET_DIR" \
        && echo "ManiSkill assets skipped at build (MANISKILL_ASSETS=skip): run focus assets download" \
            > "$MS_ASSET_DIR/NOT-DOWNLOADED"; \
    else focus assets download && focus assets check; fi

RUN useradd --create-home --shell /bin/bash focus \
    && chown -R focus:focus /opt/focus /opt/maniskill
USER focus

CMD ["focus", "--help"]
