#!/usr/bin/env bash
# One idempotent setup for a fresh Debian 12 machine (and a no-op when all is in place):
#   1. Debian packages: libmujoco-dev (MuJoCo 2.2.2, linked through FFI), python3-venv, and
#      Mesa's EGL with its software rasteriser for `c2hrl render` (libegl1, libegl-mesa0,
#      libgl1-mesa-dri: MuJoCo's renderer draws offscreen, without a display or a GPU);
#   2. the six MJCF models, extracted from the gymnasium 1.4.0 wheel on PyPI into
#      assets/mujoco/ (git-ignored), each checked against scripts/mujoco-assets.sha256;
#   3. `just`, from PyPI's rust-just wheel (about 1 s; `cargo install just` takes minutes),
#      linked next to `cargo` so that it is on PATH.
# With --latex, also pdflatex and the booktabs/array packages (texlive-latex-base,
# texlive-latex-recommended) and poppler-utils (pdftotext, pdftoppm), for the test that
# compiles the reports' LaTeX tables and reads their page back; not needed otherwise.
# Needs: a Rust toolchain (rustup), root or sudo for apt-get, and access to Debian's and
# PyPI's package servers.
set -euo pipefail
latex=false
for argument in "$@"; do
  case $argument in
    --latex) latex=true ;;
    *) echo "setup: error: unknown option $argument (known: --latex)" >&2; exit 2 ;;
  esac
done

root=$(cd "$(dirname "$0")/.." && pwd)
gymnasium_version=1.4.0
wheel=gymnasium-$gymnasium_version-py3-none-any.whl
wheel_sha256=1cb947c59e7c72d8eabb2c2274c00cd20948e69f8452a9ef4092223be24fdf0e
just_version=1.59.0
assets_dir=$root/assets/mujoco
tools_dir=$root/.tools
checksums=$root/scripts/mujoco-assets.sha256

say() { echo "setup: $*"; }
die() { echo "setup: error: $*" >&2; exit 1; }

as_root() {
  if [ "$(id -u)" = 0 ]; then "$@"
  elif command -v sudo >/dev/null; then sudo "$@"
  else die "need root (or sudo) to run: $*"
  fi
}

apt_install() {
  local missing=() package
  for package in "$@"; do
    dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  say "installing Debian packages: ${missing[*]}"
  as_root apt-get update -qq
  as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# --- 0. Rust ---------------------------------------------------------------------------
command -v cargo >/dev/null || die "cargo not found: install a Rust toolchain with rustup (https://rustup.rs), then rerun"

# --- 1. Debian packages ----------------------------------------------------------------
apt_install libmujoco-dev ca-certificates libegl1 libegl-mesa0 libgl1-mesa-dri
[ -e /usr/lib/x86_64-linux-gnu/libmujoco.so ] || [ -n "${MUJOCO_LIB_DIR:-}" ] || \
  die "libmujoco.so still missing after installing libmujoco-dev"
if $latex; then apt_install texlive-latex-base texlive-latex-recommended poppler-utils; fi

# A Python venv is only needed to fetch from PyPI; make one lazily.
venv_python() {
  if [ ! -x "$tools_dir/venv/bin/python" ]; then
    command -v python3 >/dev/null || apt_install python3
    if ! python3 -m venv "$tools_dir/venv" >/dev/null 2>&1; then
      rm -rf "$tools_dir/venv"
      apt_install python3-venv python3-pip
      python3 -m venv "$tools_dir/venv"
    fi
  fi
  echo "$tools_dir/venv/bin/python"
}

# --- 2. MuJoCo models ------------------------------------------------------------------
assets_ok() { [ -d "$assets_dir" ] && (cd "$assets_dir" && sha256sum --quiet --check "$checksums" >/dev/null 2>&1); }
if assets_ok; then
  say "MuJoCo models present and verified in $assets_dir"
else
  say "fetching the MuJoCo models from the gymnasium $gymnasium_version wheel on PyPI"
  python=$(venv_python)
  mkdir -p "$tools_dir/wheels"
  [ -f "$tools_dir/wheels/$wheel" ] || \
    "$python" -m pip download --quiet --no-deps --only-binary=:all: "gymnasium==$gymnasium_version" -d "$tools_dir/wheels"
  echo "$wheel_sha256  $tools_dir/wheels/$wheel" | sha256sum --quiet --check - || \
    die "$wheel does not have the expected sha256 $wheel_sha256; delete $tools_dir/wheels and rerun"
  staging=$(mktemp -d)
  trap 'rm -rf "$staging"' EXIT
  "$python" - "$tools_dir/wheels/$wheel" "$staging" "$checksums" <<'PY'
import sys, zipfile
wheel, out, checksums = sys.argv[1:]
names = [line.split()[1] for line in open(checksums) if line.strip()]
with zipfile.ZipFile(wheel) as z:
    for name in names:
        with open(f"{out}/{name}", "wb") as f:
            f.write(z.read(f"gymnasium/envs/mujoco/assets/{name}"))
PY
  (cd "$staging" && sha256sum --quiet --check "$checksums") || \
    die "a model extracted from $wheel does not match scripts/mujoco-assets.sha256 (see above); nothing was installed"
  mkdir -p "$assets_dir"
  cp "$staging"/*.xml "$assets_dir/"
  assets_ok || die "the models in $assets_dir do not verify after copying"
  say "six MuJoCo models verified and installed in $assets_dir"
fi

# --- 3. just ---------------------------------------------------------------------------
if command -v just >/dev/null; then
  say "just present: $(just --version)"
else
  # Its own venv outside the clone, so the link stays valid when this clone goes away.
  just_venv=${XDG_DATA_HOME:-$HOME/.local/share}/c2hrl/just-$just_version
  if [ ! -x "$just_venv/bin/just" ]; then
    python=$(venv_python)
    "$python" -m venv "$just_venv"
    "$just_venv/bin/python" -m pip install --quiet "rust-just==$just_version"
  fi
  cargo_bin=$(dirname "$(command -v cargo)")
  ln -sf "$just_venv/bin/just" "$cargo_bin/just"
  say "installed just $just_version as $cargo_bin/just"
fi
say "done"
