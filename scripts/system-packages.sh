#!/usr/bin/env bash
# Debian packages the tests need: offscreen OpenGL for MuJoCo's renderer (MUJOCO_GL=egl),
# Chromium for the studio's browser tests (Playwright drives /usr/bin/chromium; it never
# downloads a browser of its own) and PostgreSQL for the tuner's distributed-study test (it
# starts a throwaway server of its own from /usr/lib/postgresql/*/bin; the Debian service that
# the package sets up is not used). Installs what is missing when it can (root with apt-get);
# otherwise it says what is missing: the rendering tests then fail, the browser and PostgreSQL
# tests skip.
set -euo pipefail
PACKAGES="libegl1 libgl1-mesa-dri chromium postgresql"
if dpkg -s $PACKAGES >/dev/null 2>&1; then
  exit 0
fi
if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $PACKAGES >/dev/null
else
  echo "note: the rendering and browser tests need the Debian packages $PACKAGES;" \
       "install them as root (apt-get install $PACKAGES)" >&2
fi
