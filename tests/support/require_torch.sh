# Sourced by the shell tests: require_torch <python> exits the test when <python> cannot
# import torch: skipped (ctest's SKIP_REGULAR_EXPRESSION "SKIPPED:") or, under CI=true,
# failed, as a green CI must mean every test ran.
require_torch() {
  local python=$1
  if "${python}" -c 'import torch' 2>/dev/null; then return 0; fi
  if [[ "${CI:-}" == "true" || "${CI:-}" == "1" ]]; then
    echo "FAILED: ${python} has no torch (the backbone export needs it), and CI=true forbids skipping"
    exit 1
  fi
  echo "SKIPPED: ${python} has no torch (the backbone export needs it)"
  exit 0
}
