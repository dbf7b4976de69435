#!/usr/bin/env bash
# Install the MARL libraries that the examples in examples/ use (issue 7). Idempotent.
#
#   bash examples/install_extras.sh            # all of them
#   bash examples/install_extras.sh main rllib # only some: main | rllib | benchmarl
#
# torch stays at the CPU wheel 2.13.0 that lies on the project's machines: every pip command
# below names torch==2.13.0, since an unpinned torch pulls a multi-GB CUDA build.
#
# Where a library pins something the project's own venv cannot have, it gets a venv of its own
# under .venvs/ (created with the base interpreter, the package installed editable into it):
#   main       .venv               torchrl + tensordict (TorchRL example), supersuit (SB3 example),
#                                  ray[default] (eval's Ray backend, tested on a local instance)
#   rllib      .venvs/rllib        ray[rllib]: pins gymnasium==1.2.2 (the project has 1.4)
#   benchmarl  .venvs/benchmarl    benchmarl 1.5.2: pins torchrl<0.12 (so tensordict<0.12)
#
# Environment: PYTHON (the main venv's interpreter, default .venv/bin/python),
# BASE_PYTHON (the interpreter new venvs are made from, default python3), FORCE=1 (run pip even
# where the stamp file says the same set is installed already).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
PY="${PYTHON:-$ROOT/.venv/bin/python}"
BASE_PYTHON="${BASE_PYTHON:-python3}"
TORCH_PIN="torch==2.13.0"

MAIN_REQS=("torchrl==0.15.0" "tensordict==0.15.7" "supersuit==3.11.0" "ray[default]==2.61.0")
RLLIB_REQS=("ray[rllib]==2.61.0")
BENCHMARL_REQS=("benchmarl==1.5.2" "torchrl==0.11.1" "tensordict==0.11.0")

log() { echo "[install_extras] $*"; }

# Run pip unless the stamp file says this exact set was installed already for this ROOT.
pip_install() {  # pip_install PYTHON STAMP REQ...
    local py="$1" stamp="$2"
    shift 2
    local want="$ROOT $TORCH_PIN $*"
    if [[ "${FORCE:-0}" != 1 && -f "$stamp" && "$(cat "$stamp")" == "$want" ]]; then
        log "up to date: $*"
        return 0
    fi
    log "installing into $(dirname "$(dirname "$py")"): $*"
    "$py" -m pip install --disable-pip-version-check -q "$TORCH_PIN" "$@"
    check_torch "$py"
    echo "$want" >"$stamp"
}

check_torch() {
    local v
    v="$("$1" -c 'import torch; print(torch.__version__)')"
    if [[ "$v" != 2.13.0* ]]; then
        echo "[install_extras] torch is $v in $1, expected 2.13.0" >&2
        exit 1
    fi
}

make_venv() {  # make_venv NAME REQ...
    local name="$1"
    shift
    local dir="$ROOT/.venvs/$name"
    if [[ ! -x "$dir/bin/python" ]]; then
        log "creating $dir"
        "$BASE_PYTHON" -m venv "$dir"
    fi
    pip_install "$dir/bin/python" "$dir/.hetswarm-extras" -e "$ROOT" pytest "$@"
}

targets=("$@")
[[ ${#targets[@]} -eq 0 ]] && targets=(main rllib benchmarl)
for t in "${targets[@]}"; do
    case "$t" in
        main) pip_install "$PY" "$(dirname "$(dirname "$PY")")/.hetswarm-extras" "${MAIN_REQS[@]}" ;;
        rllib) make_venv rllib "${RLLIB_REQS[@]}" ;;
        benchmarl) make_venv benchmarl "${BENCHMARL_REQS[@]}" ;;
        *) echo "unknown target $t (main | rllib | benchmarl)" >&2; exit 2 ;;
    esac
done
