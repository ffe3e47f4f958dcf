#!/usr/bin/env bash
# Mutation testing of one module with a fast test subset (mutmut 3), in a throw-away copy of the repository, so the
# working tree (and its pyproject.toml) is never touched and no mutants/ folder appears in it.
#
#   scripts/mutate.sh [-k EXPRESSION] [-t MULTIPLIER] MODULE [TESTS...]
#   scripts/mutate.sh tmc_mujoco/control/lqr.py tests/control/test_lqr_oracle.py
#   scripts/mutate.sh -k "not mujoco and not cli" -t 3 tmc_mujoco/core/sync.py tests/core/test_sync.py
#
# -k: a pytest -k expression that selects the fast tests of the files named (every mutant runs them);
# -t: mutmut's timeout multiplier (a mutant is a timeout after MULTIPLIER x its tests' clean duration; default 3).
# Environment: MUTMUT_CHILDREN (default 2), MUTMUT_TIMEOUT (seconds for the whole run, default 600),
# KEEP=1 keeps the copy (to inspect survivors with `mutmut show NAME` there). Needs `pip install "mutmut>=3.3,<4"`.
# Prints the survivors and a one-line count; exit status 0 if the run completed, whatever survived.
set -euo pipefail
usage="usage: scripts/mutate.sh [-k EXPRESSION] [-t MULTIPLIER] MODULE [TESTS...]"
select="" multiplier=3
while [ $# -gt 0 ]; do
    case $1 in
        -k) [ $# -ge 2 ] || { echo "-k needs a pytest expression; $usage" >&2; exit 2; }; select=$2; shift 2 ;;
        -t) [ $# -ge 2 ] || { echo "-t needs a number; $usage" >&2; exit 2; }; multiplier=$2; shift 2 ;;
        --) shift; break ;;
        -*) echo "unknown option $1; $usage" >&2; exit 2 ;;
        *) break ;;
    esac
done
[[ $multiplier =~ ^[0-9]+([.][0-9]+)?$ ]] && [[ ! $multiplier =~ ^0+([.]0+)?$ ]] ||
    { echo "-t: the timeout multiplier must be a positive number, got '$multiplier'" >&2; exit 2; }
module=${1:?$usage}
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
toml_str() { local x=${1//\\/\\\\}; printf '"%s"' "${x//\"/\\\"}"; }
py_list() { local out="" x; for x in "$@"; do out+="$(toml_str "$x"), "; done; echo "[${out%, }]"; }
pytest_args=(-q -p no:cacheprovider -x -m "not slow")
[ -z "$select" ] || pytest_args+=(-k "$select")
cat >> "$work/pyproject.toml" <<TOML

[tool.mutmut]
source_paths = ["tmc_mujoco/"]
only_mutate = ["$module"]
also_copy = ["models/", "scenarios/", "sweeps/"]
pytest_add_cli_args = $(py_list "${pytest_args[@]}")
timeout_multiplier = $multiplier
pytest_add_cli_args_test_selection = $(py_list "${tests[@]}")
TOML
cd "$work"
status=0
timeout "${MUTMUT_TIMEOUT:-600}" mutmut run --max-children "${MUTMUT_CHILDREN:-2}" || status=$?
[ $status -eq 124 ] && echo "mutmut stopped after ${MUTMUT_TIMEOUT:-600} s (partial results below)" >&2
mutmut results || true
echo "== $module: $(mutmut results --all true 2>/dev/null | grep -c ': killed' || true) killed," \
     "$(mutmut results 2>/dev/null | grep -c ': survived' || true) survived" \
     "(tests: ${tests[*]}${select:+, -k \"$select\"}; timeout x$multiplier)"
[ "${KEEP:-0}" = 1 ] && echo "copy kept in $work"
exit $(( status == 124 ? 0 : status ))
