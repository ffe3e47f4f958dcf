#!/usr/bin/env bash
# Mutation testing of one module with a fast test subset (mutmut 3), in a throw-away copy of the repository, so the
# working tree (and its pyproject.toml) is never touched and no mutants/ folder appears in it.
#
#   scripts/mutate.sh MODULE [PYTEST ARGS...]
#   scripts/mutate.sh tmc_mujoco/control/lqr.py tests/control/test_lqr_oracle.py
#   scripts/mutate.sh tmc_mujoco/core/planner.py tests/core/test_near_curve.py tests/core/test_planner.py -x
#
# Environment: MUTMUT_CHILDREN (default 2), MUTMUT_TIMEOUT (seconds for the whole run, default 600),
# KEEP=1 keeps the copy (to inspect survivors with `mutmut show NAME` there). Needs `pip install "mutmut>=3.3,<4"`.
# Prints the survivors and a one-line count; exit status 0 if the run completed, whatever survived.
set -euo pipefail
module=${1:?usage: scripts/mutate.sh MODULE [PYTEST ARGS...]}
shift
tests=("$@")
[ ${#tests[@]} -gt 0 ] || tests=(tests/core tests/control)
repo=$(cd "$(dirname "$0")/.." && pwd)
[ -f "$repo/$module" ] || { echo "no such module: $module" >&2; exit 2; }
command -v mutmut >/dev/null || { echo "mutmut not installed: pip install 'mutmut>=3.3,<4'" >&2; exit 2; }
work=$(mktemp -d /tmp/tmc-mutmut.XXXXXX)
[ "${KEEP:-0}" = 1 ] || trap 'rm -rf "$work"' EXIT
# the package, its data folders and the tests; no .git, .venv or earlier mutants
tar -C "$repo" --exclude=.git --exclude=.venv --exclude=mutants --exclude='__pycache__' --exclude='*.egg-info' \
    -cf - . | tar -C "$work" -xf -
py_list() { local out="" x; for x in "$@"; do out+="\"$x\", "; done; echo "[${out%, }]"; }
cat >> "$work/pyproject.toml" <<TOML

[tool.mutmut]
source_paths = ["tmc_mujoco/"]
only_mutate = ["$module"]
also_copy = ["models/", "scenarios/", "sweeps/"]
pytest_add_cli_args = ["-q", "-p", "no:cacheprovider", "-x", "-m", "not slow"]
pytest_add_cli_args_test_selection = $(py_list "${tests[@]}")
TOML
cd "$work"
status=0
timeout "${MUTMUT_TIMEOUT:-600}" mutmut run --max-children "${MUTMUT_CHILDREN:-2}" || status=$?
[ $status -eq 124 ] && echo "mutmut stopped after ${MUTMUT_TIMEOUT:-600} s (partial results below)" >&2
mutmut results || true
echo "== $module: $(mutmut results --all true 2>/dev/null | grep -c ': killed' || true) killed," \
     "$(mutmut results 2>/dev/null | grep -c ': survived' || true) survived" \
     "(tests: ${tests[*]})"
[ "${KEEP:-0}" = 1 ] && echo "copy kept in $work"
exit $(( status == 124 ? 0 : status ))
