#!/usr/bin/env bash
# Checks that every C++ file follows .clang-format (clang-format 14, Debian 12's).
#   bash scripts/check_format.sh          # lists the files that differ; exit 1 if any
#   bash scripts/check_format.sh --fix    # rewrites them in place
# Without clang-format it exits 77 (ctest's "skipped"), or 1 when CI=true.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang-format >/dev/null 2>&1; then
  echo "check_format.sh: clang-format is not installed (apt-get install clang-format)"
  [[ "${CI:-}" == "true" || "${CI:-}" == "1" ]] && exit 1
  exit 77
fi
mapfile -t files < <(git ls-files --cached --others --exclude-standard -- 'src/*.cpp' 'src/*.h' 'tests/*.cpp' 'tests/*.h' \
  'benchmarks/*.cpp' 'benchmarks/*.h' 'examples/*.cpp' 'examples/*.h' 2>/dev/null ||
  find src python tests benchmarks examples -name '*.cpp' -o -name '*.h' 2>/dev/null)
if [[ "${1:-}" == "--fix" ]]; then
  clang-format -i "${files[@]}"
  exit 0
fi
# One clang-format process for all files; the file names come from its diagnostics.
bad=()
if ! output=$(clang-format --dry-run --Werror "${files[@]}" 2>&1); then
  mapfile -t bad < <(grep -oE '^[^:]+:[0-9]+:[0-9]+: error' <<<"${output}" | cut -d: -f1 | sort -u)
  [[ ${#bad[@]} -eq 0 ]] && bad=("(clang-format failed: ${output:0:200})")
fi
if [[ ${#bad[@]} -gt 0 ]]; then
  echo "check_format.sh: ${#bad[@]} of ${#files[@]} files do not follow .clang-format:"
  printf '  %s\n' "${bad[@]}"
  echo "fix them with: bash scripts/check_format.sh --fix"
  exit 1
fi
echo "check_format.sh: all ${#files[@]} files follow .clang-format ($(clang-format --version))"
