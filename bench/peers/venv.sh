#!/usr/bin/env bash
# Makes (or checks) the peers' virtual environment in DIR: PyTorch, Gymnasium 1.4.0 with
# MuJoCo's Python bindings, pinned in requirements.txt. Python 3.11 (the bindings' pinned
# release has wheels up to 3.11; the machine's python3 is used when it is 3.11, else
# python3.11); every other package at the version of constraints.txt. Idempotent: a venv made
# from the same two files and interpreter is kept.
set -euo pipefail
venv=${1:?usage: venv.sh DIR}
here=$(cd "$(dirname "$0")" && pwd)
requirements=$here/requirements.txt
constraints=$here/constraints.txt
die() { echo "bench-peers: error: $*" >&2; exit 1; }
python=
for candidate in python3 python3.11; do
  if command -v "$candidate" >/dev/null &&
     [ "$("$candidate" -c 'import sys; print(sys.version_info[:2] == (3, 11))')" = True ]; then
    python=$(command -v "$candidate"); break
  fi
done
[ -n "$python" ] || die "the peers need Python 3.11 (python3 or python3.11 on PATH; Debian 12: apt-get install python3 python3-venv)"
want="$(cat "$requirements" "$constraints" | sha256sum | cut -d' ' -f1) $("$python" -c 'import sys; print(sys.version.split()[0])')"
stamp=$venv/.requirements.sha256
if [ -x "$venv/bin/python" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then
  exit 0
fi
"$python" -m venv --clear "$venv" || die "could not make a venv in $venv (Debian: apt-get install python3-venv)"
echo "bench-peers: installing PyTorch and Gymnasium into $venv (about 6 GB from PyPI the first time)"
"$venv/bin/pip" install --quiet --disable-pip-version-check -r "$requirements" -c "$constraints"
echo "$want" > "$stamp"
